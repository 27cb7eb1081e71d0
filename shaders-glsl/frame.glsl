// Set 0 of the lit passes (forward and deferred lighting): the per-frame uniforms (camera,
// lights, shadow matrices) and the shadow maps. Must match vk-backend/src/passes/forward.rs.
#ifndef COAL_FRAME_GLSL
#define COAL_FRAME_GLSL

#define MAX_LIGHTS 64
#define LIGHT_DIRECTIONAL 0u
#define LIGHT_POINT 1u
#define LIGHT_SPOT 2u

struct Light {
    // xyz: world position, w: range (distance where the light fades to zero).
    vec4 position_range;
    // xyz: unit direction the light travels, w: kind (LIGHT_*) as a float.
    vec4 direction_kind;
    // rgb: colour times intensity.
    vec4 radiance;
    // x: cos(inner cone), y: cos(outer cone), z: shadow map index (negative: none).
    vec4 cone;
};

#define MAX_SHADOWS 4

layout(set = 0, binding = 0) uniform FrameUniforms {
    mat4 view_proj;
    vec4 camera_pos;
    vec4 sky_ambient;
    vec4 ground_ambient;
    // rgb: the clear colour, where no surface was drawn.
    vec4 background;
    // x: number of lights in use.
    uvec4 light_count;
    Light lights[MAX_LIGHTS];
    // Clip-from-world of each shadow map (depth 0..1, standard Z).
    mat4 shadow_matrices[MAX_SHADOWS];
    // x: world size of one texel (orthographic) or per unit of distance (perspective),
    // y: normal offset in texels, z: 1 for perspective, w: filter (see shadow.glsl).
    vec4 shadow_params[MAX_SHADOWS];
} frame;

// Separate bindings, not an array: lavapipe cannot index sampler arrays dynamically.
layout(set = 0, binding = 1) uniform sampler2DShadow shadow_map0;
layout(set = 0, binding = 2) uniform sampler2DShadow shadow_map1;
layout(set = 0, binding = 3) uniform sampler2DShadow shadow_map2;
layout(set = 0, binding = 4) uniform sampler2DShadow shadow_map3;

#endif
