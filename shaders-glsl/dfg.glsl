// The DFG integral of the split-sum approximation (Karis 2013, "Real Shading in Unreal Engine
// 4"; in Filament's form, "Physically Based Rendering in Filament", section 5.3.4): the GGX
// lobe's directional albedo, integrated by GGX importance sampling over a Hammersley set. The
// DFG lookup table (dfg_lut.comp) and the white furnace test (furnace_test.comp) both use it.
#ifndef COAL_DFG_GLSL
#define COAL_DFG_GLSL

#include "brdf.glsl"

// Point i of an n-point Hammersley set in [0, 1)^2 (radical inverse in base 2).
vec2 hammersley(uint i, uint n) {
    return vec2(float(i) / float(n), float(bitfieldReverse(i)) * 2.3283064365386963e-10);
}

// A half vector around +Z with density D(h) (N.H) for GGX `alpha` (Walter et al. 2007).
vec3 importance_sample_ggx(vec2 u, float alpha) {
    float a2 = alpha * alpha;
    float phi = 2.0 * BRDF_PI * u.y;
    float cos_theta = sqrt((1.0 - u.x) / max(1.0 + (a2 - 1.0) * u.x, 1e-20));
    float sin_theta = sqrt(max(1.0 - cos_theta * cos_theta, 0.0));
    return vec3(sin_theta * cos(phi), sin_theta * sin(phi), cos_theta);
}

// x: the integral of D V (1 - V.H)^5 N.L, y: the integral of D V N.L (the albedo of a
// white metal, f0 = 1), over the hemisphere around +Z for a viewer at `n_dot_v`, with
// `samples` GGX samples. Schlick's F = f0 + (1 - f0) Fc makes any f0's albedo
// f0 (y - x) + x = mix(x, y, f0).
vec2 dfg_integrate(float n_dot_v, float perceptual_roughness, uint samples) {
    float nv = clamp(n_dot_v, MIN_N_DOT_V, 1.0);
    float perceptual = clamp(perceptual_roughness, MIN_PERCEPTUAL_ROUGHNESS, 1.0);
    float alpha = max(perceptual * perceptual, MIN_ROUGHNESS);
    vec3 v = vec3(sqrt(1.0 - nv * nv), 0.0, nv);
    vec2 sum = vec2(0.0);
    for (uint i = 0u; i < samples; ++i) {
        vec3 h = importance_sample_ggx(hammersley(i, samples), alpha);
        float v_dot_h = dot(v, h);
        vec3 l = 2.0 * v_dot_h * h - v;
        float n_dot_l = l.z;
        if (n_dot_l > 0.0 && v_dot_h > 0.0) {
            // D V N.L over the sample's density D N.H / (4 V.H).
            float g = 4.0 * v_smith_ggx_correlated(alpha, nv, n_dot_l) * n_dot_l * v_dot_h / max(h.z, 1e-8);
            float fc = brdf_pow5(1.0 - v_dot_h);
            sum += vec2(g * fc, g);
        }
    }
    return sum / float(max(samples, 1u));
}

// Where to sample a DFG table of `size` texels for (N.V, perceptual roughness): texel i holds
// i / (size - 1), so both ends of each axis (a mirror, full roughness, normal incidence) sit on
// texel centres instead of being clamped half a texel short.
vec2 dfg_lut_uv(float n_dot_v, float perceptual_roughness, vec2 size) {
    vec2 at = clamp(vec2(n_dot_v, perceptual_roughness), 0.0, 1.0);
    return (at * (size - 1.0) + 0.5) / size;
}

// Multiple-scattering energy compensation (Kulla and Conty 2017, "Revisiting Physically Based
// Shading at Imageworks", in Filament's approximation): the single-scattering lobe lacks
// 1 - E of white energy, so scale the specular lobe by 1 + f0 (1 / E - 1), E = dfg.y.
vec3 dfg_energy_compensation(vec3 f0, vec2 dfg) {
    return vec3(1.0) + clamp(f0, 0.0, 1.0) * (1.0 / max(dfg.y, 1e-4) - 1.0);
}

#endif
