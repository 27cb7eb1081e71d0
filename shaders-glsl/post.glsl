// Shared interface of the full-screen post-processing passes (bloom, tonemap): two input
// textures and a few parameters. Must match vk-backend/src/passes/post.rs.
#ifndef COAL_POST_GLSL
#define COAL_POST_GLSL

layout(set = 0, binding = 0) uniform sampler2D input_a;
layout(set = 0, binding = 1) uniform sampler2D input_b;

layout(push_constant) uniform PostConstants {
    // Tonemap: x exposure, y curve, z bloom intensity. Bloom bright: x threshold.
    vec4 params;
    // xy: texel size of input_a.
    vec4 texel;
    // The ground grid: world-from-clip.
    mat4 matrix;
} post;

#endif
