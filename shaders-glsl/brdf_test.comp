// Evaluates brdf.glsl over a grid of inputs for tests/shader_hard_cases.rs (through
// coal_vk::harness::run_compute). Layout must match that test.
//
// Inputs, 4 vec4 per invocation:
//   0: n.xyz (any length, zero allowed), perceptual roughness
//   1: v.xyz, metallic
//   2: l.xyz, c1 (a raw cosine for the scalar term functions)
//   3: base_color.rgb, c2 (a second raw cosine)
// Outputs, 6 vec4 per invocation:
//   0: D, V, N.V (clamped), N.L (clamped)
//   1: F.rgb, N.H
//   2: brdf_direct().rgb, N.L before clamping
//   3: specular (D V F).rgb, V.H
//   4: diffuse.rgb, GGX alpha after clamping
//   5: d_ggx(r^2, c1), v_smith_ggx_correlated(r^2, c1, c2), f_schlick(base_color, c2).r,
//      f_schlick(base_color, c1).r  (r = the raw perceptual roughness: no clamp before the call)
#version 450
#extension GL_GOOGLE_include_directive : require

#include "brdf.glsl"

layout(local_size_x = 64) in;

layout(std430, set = 0, binding = 0) readonly buffer Inputs {
    vec4 inputs[];
};
layout(std430, set = 0, binding = 1) writeonly buffer Outputs {
    vec4 outputs[];
};
layout(push_constant) uniform Grid {
    // x: invocations, y: vec4 inputs per invocation, z: vec4 outputs per invocation.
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
    vec4 c = inputs[src + 2];
    vec4 d = inputs[src + 3];

    BrdfTerms t = brdf_terms(d.rgb, b.w, a.w, a.xyz, b.xyz, c.xyz);
    vec3 total = brdf_direct(d.rgb, b.w, a.w, a.xyz, b.xyz, c.xyz);

    float r2 = a.w * a.w;
    float c1 = c.w;
    float c2 = d.w;
    outputs[dst + 0] = vec4(t.d, t.v, t.n_dot_v, t.n_dot_l);
    outputs[dst + 1] = vec4(t.f, t.n_dot_h);
    outputs[dst + 2] = vec4(total, t.n_dot_l_raw);
    outputs[dst + 3] = vec4(t.specular, t.v_dot_h);
    outputs[dst + 4] = vec4(t.diffuse, t.roughness);
    outputs[dst + 5] = vec4(d_ggx(r2, c1), v_smith_ggx_correlated(r2, c1, c2), f_schlick(d.rgb, c2).r,
                            f_schlick(d.rgb, c1).r);
}
