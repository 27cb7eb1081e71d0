// Evaluates shadow_math.glsl and packing.glsl over hard cases for tests/shader_shadow.rs
// (through coal_vk::harness::run_compute). Layout must match that test.
//
// Inputs, 4 vec4 per invocation:
//   0: light-to-surface direction (any length, zero allowed), N.L
//   1: texel world size, normal offset in texels, receiver depth, blocker depth
//   2: shadow_extra: faces, PCSS size, near, far
//   3: normal.xyz (any length), roughness
// Outputs, 5 vec4 per invocation:
//   0: cube face, normal offset, linear depth of the receiver, of the blocker
//   1: the face's tile for a 64-texel-high atlas (min.xy, max.xy)
//   2: atlas uv of the face's centre, PCSS penumbra (perspective), PCSS penumbra (orthographic)
//   3: the packed G-buffer normal for (receives shadows = face is even, Blinn-Phong = face > 2)
//   4: unpacked after a round trip through half floats: n.xyz, roughness + 2 * receives
//      + 4 * Blinn-Phong (the flags back as numbers)
#version 450
#extension GL_GOOGLE_include_directive : require

#include "shadow_math.glsl"
#include "packing.glsl"

layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 0) readonly buffer Inputs {
    vec4 inputs[];
};
layout(std430, set = 0, binding = 1) writeonly buffer Outputs {
    vec4 outputs[];
};
layout(push_constant) uniform Grid {
    uvec4 shape;
} grid;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= grid.shape.x) {
        return;
    }
    uint src = i * grid.shape.y;
    uint dst = i * grid.shape.z;
    vec4 a = inputs[src + 0];
    vec4 b = inputs[src + 1];
    vec4 extra = inputs[src + 2];
    vec4 d = inputs[src + 3];

    int face = shadow_cube_face(a.xyz);
    bool cube = extra.x > 1.5;
    float offset = shadow_normal_offset(b.x, b.y, a.w);
    outputs[dst + 0] = vec4(float(face), offset, shadow_linear_depth(b.z, extra.z, extra.w),
                            shadow_linear_depth(b.w, extra.z, extra.w));
    // A cube's faces as a 3 x 2 grid of regions, or one region filling the image.
    vec4 rect = cube ? vec4(vec2(face % 3, face / 3) / vec2(3.0, 2.0), vec2(face % 3 + 1, face / 3 + 1) / vec2(3.0, 2.0))
                     : vec4(0.0, 0.0, 1.0, 1.0);
    outputs[dst + 1] = shadow_rect_tile(rect, vec2(1.0 / 192.0, 1.0 / 128.0));
    outputs[dst + 2] = vec4(shadow_rect_uv(rect, vec2(0.5)), pcss_penumbra(b.z, b.w, true, extra),
                            pcss_penumbra(b.z, b.w, false, extra));
    vec4 packed = pack_gbuffer_normal(d.xyz, d.w, face % 2 == 0, face > 2);
    outputs[dst + 3] = packed;
    // What an RGBA16F attachment stores.
    vec4 stored = vec4(unpackHalf2x16(packHalf2x16(packed.xy)), unpackHalf2x16(packHalf2x16(packed.zw)));
    GBufferSurface s = unpack_gbuffer_normal(stored);
    outputs[dst + 4] = vec4(s.n, s.roughness + (s.receives_shadows ? 2.0 : 0.0) + (s.blinn_phong ? 4.0 : 0.0));
}
