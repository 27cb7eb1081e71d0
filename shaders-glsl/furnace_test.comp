// The white furnace test (tests/shader_hard_cases.rs): a white metal (f0 = 1) under uniform
// radiance 1 must reflect 1 at every roughness and view angle. Integrates brdf.glsl's specular
// lobe by GGX importance sampling, then applies the energy compensation read from the DFG
// lookup table the renderer generated (binding 2).
//
// Input, 1 vec4 per invocation: N.V, perceptual roughness, samples, unused.
// Output, 1 vec4: reflected radiance without compensation, with it, the table's dfg.y, and
// dfg_integrate's y at the same point (the table's own integral, unrounded).
#version 450
#extension GL_GOOGLE_include_directive : require

#include "dfg.glsl"

layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 0) readonly buffer Inputs {
    vec4 inputs[];
};
layout(std430, set = 0, binding = 1) writeonly buffer Outputs {
    vec4 outputs[];
};
layout(set = 0, binding = 2) uniform sampler2D dfg_lut;
layout(push_constant) uniform Grid {
    uvec4 shape;
} grid;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= grid.shape.x) {
        return;
    }
    vec4 input_ = inputs[i * grid.shape.y];
    float n_dot_v = input_.x;
    float perceptual = input_.y;
    uint samples = uint(input_.z);
    vec3 n = vec3(0.0, 0.0, 1.0);
    vec3 v = vec3(sqrt(max(1.0 - n_dot_v * n_dot_v, 0.0)), 0.0, n_dot_v);
    float alpha = max(clamp(perceptual, MIN_PERCEPTUAL_ROUGHNESS, 1.0) * clamp(perceptual, MIN_PERCEPTUAL_ROUGHNESS, 1.0),
                      MIN_ROUGHNESS);
    float reflected = 0.0;
    for (uint s = 0u; s < samples; ++s) {
        // A rotated sequence: not the table's own sample points.
        vec2 u = fract(hammersley(s, samples) + vec2(0.5, 0.25));
        vec3 h = importance_sample_ggx(u, alpha);
        vec3 l = 2.0 * dot(v, h) * h - v;
        BrdfTerms t = brdf_terms(vec3(1.0), 1.0, perceptual, n, v, l);
        // Radiance 1 from every direction: the specular lobe times N.L over the sample density.
        float pdf = t.d * t.n_dot_h / max(4.0 * t.v_dot_h, 1e-8);
        if (t.n_dot_l > 0.0 && pdf > 0.0) {
            reflected += t.specular.r * t.n_dot_l / pdf;
        }
    }
    reflected /= float(max(samples, 1u));
    vec2 dfg = textureLod(dfg_lut, dfg_lut_uv(n_dot_v, perceptual, vec2(textureSize(dfg_lut, 0))), 0.0).rg;
    float compensated = reflected * dfg_energy_compensation(vec3(1.0), dfg).r;
    outputs[i * grid.shape.z] = vec4(reflected, compensated, dfg.y, dfg_integrate(n_dot_v, perceptual, 1024u).y);
}
