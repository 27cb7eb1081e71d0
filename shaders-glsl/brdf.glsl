// Cook-Torrance microfacet BRDF for direct light: GGX (Trowbridge-Reitz) distribution,
// height-correlated Smith visibility and Schlick Fresnel, plus a Lambert diffuse lobe; the forms
// and clamps follow Filament ("Physically Based Rendering in Filament", shaders/src/brdf.fs and
// common_material.fs).
//
// Naming follows Filament: `perceptual_roughness` is what a material stores, `roughness` is the
// GGX alpha = perceptual_roughness^2.
//
// Every function here is finite for every finite input: N.V and N.L of any sign, N.H = 1,
// roughness 0, f0 = 1 and zero-length vectors. tests/shader_hard_cases.rs checks that on the
// device through brdf_test.comp.
#ifndef COAL_BRDF_GLSL
#define COAL_BRDF_GLSL

const float BRDF_PI = 3.14159265358979;

// Filament's desktop (fp32) clamps, common_material.fs: MIN_PERCEPTUAL_ROUGHNESS 0.045 and
// MIN_ROUGHNESS = 0.045^2 = 0.002025. Without them roughness 0 makes GGX a Dirac delta
// (D = 1 / (pi alpha^2) is infinite at N.H = 1). At 0.002025 the peak is ~7.8e4, far inside fp32.
// (Filament's mobile/fp16 values are 0.089 and 0.007921; later Filament versions raised the fp32
// floor to 0.06 against highlight aliasing, which is an image-quality choice, not a numerical one.)
const float MIN_PERCEPTUAL_ROUGHNESS = 0.045;
const float MIN_ROUGHNESS = 0.002025;
// Filament's MIN_N_DOT_V (clampNoV, after Neubelt and Pettineo 2013, "Crafting a Next-gen
// Material Pipeline for The Order: 1886"): N.V <= 0 happens on silhouettes with interpolated or
// mapped normals, and the visibility term divides by it.
const float MIN_N_DOT_V = 1e-4;

// Like lighting.glsl's safe_normalize, named apart so brdf.glsl and lighting.glsl can be
// included together in either order (GLSL has no way to guard a function that another file
// defines unguarded). The threshold keeps the squares of the components of any accepted vector
// far above fp32's smallest normal number.
vec3 brdf_safe_normalize(vec3 v, vec3 fallback) {
    float len2 = dot(v, v);
    return len2 > 1e-20 ? v * inversesqrt(len2) : fallback;
}

float brdf_pow5(float x) {
    float x2 = x * x;
    return x2 * x2 * x;
}

// GGX / Trowbridge-Reitz NDF (Walter et al. 2007), in Filament's form
// D = (alpha / ((1 - N.H^2) + (N.H alpha)^2))^2 / pi, given 1 - N.H^2 directly: computed from
// the vectors with Lagrange's identity |n x h|^2 = 1 - (n.h)^2, as Filament's mobile path does,
// it keeps the precision that 1 - N.H^2 loses to cancellation in the highlight, where the
// lobe at MIN_ROUGHNESS is only ~alpha^2 = 4e-6 wide in 1 - N.H^2.
//
// The denominator is (1 - N.H^2) + N.H^2 alpha^2 >= alpha^2 for unit vectors; clamping it there
// changes nothing exact and turns the inconsistent inputs rounding can produce into the bound
// D <= 1 / (pi alpha^2).
float d_ggx_sin2(float roughness, float n_dot_h, float one_minus_n_dot_h2) {
    float alpha = clamp(roughness, MIN_ROUGHNESS, 1.0);
    float n_dot_h_c = clamp(n_dot_h, 0.0, 1.0);
    float a = n_dot_h_c * alpha;
    float denominator = max(max(one_minus_n_dot_h2, 0.0) + a * a, alpha * alpha);
    float k = alpha / denominator;
    return k * k * (1.0 / BRDF_PI);
}

// GGX NDF from N.H alone; 1 - N.H^2 as (1 - N.H)(1 + N.H), which is exact for the given N.H.
float d_ggx(float roughness, float n_dot_h) {
    float c = clamp(n_dot_h, 0.0, 1.0);
    return d_ggx_sin2(roughness, c, (1.0 - c) * (1.0 + c));
}

// Height-correlated Smith-GGX visibility V = G2 / (4 N.L N.V) (Heitz 2014, "Understanding the
// Masking-Shadowing Function in Microfacet-Based BRDFs"), exactly as Filament's
// V_SmithGGXCorrelated writes it. N.V is clamped to MIN_N_DOT_V and alpha to MIN_ROUGHNESS, so the
// denominator is at least N.V alpha ~ 2e-7: V <= 0.5 / (alpha (N.V + N.L)) and also
// V <= 1 / (4 N.L N.V).
float v_smith_ggx_correlated(float roughness, float n_dot_v, float n_dot_l) {
    float alpha = clamp(roughness, MIN_ROUGHNESS, 1.0);
    float nv = clamp(n_dot_v, MIN_N_DOT_V, 1.0);
    float nl = clamp(n_dot_l, 0.0, 1.0);
    float a2 = alpha * alpha;
    float lambda_v = nl * sqrt((nv - a2 * nv) * nv + a2);
    float lambda_l = nv * sqrt((nl - a2 * nl) * nl + a2);
    return 0.5 / (lambda_v + lambda_l);
}

// v_smith_ggx_correlated with the view's half computed already: `a2` = alpha^2 and
// `view_term` = sqrt((nv - a2 nv) nv + a2), both from the clamped values as above.
float v_smith_ggx_correlated_view(float a2, float nv, float view_term, float n_dot_l) {
    float nl = clamp(n_dot_l, 0.0, 1.0);
    float lambda_v = nl * view_term;
    float lambda_l = nv * sqrt((nl - a2 * nl) * nl + a2);
    return 0.5 / (lambda_v + lambda_l);
}

// Schlick's Fresnel approximation (Schlick 1994) with f90 = 1; inside [f0, 1] for f0 in [0, 1].
vec3 f_schlick(vec3 f0, float v_dot_h) {
    vec3 f0_c = clamp(f0, 0.0, 1.0);
    float fc = brdf_pow5(1.0 - clamp(v_dot_h, 0.0, 1.0));
    return f0_c + (vec3(1.0) - f0_c) * fc;
}

// Everything brdf_direct evaluates, for passes that want the lobes apart and for the shader tests.
struct BrdfTerms {
    // GGX NDF.
    float d;
    // Height-correlated Smith visibility (includes 1 / (4 N.L N.V)).
    float v;
    // Schlick Fresnel at V.H.
    vec3 f;
    // D V F.
    vec3 specular;
    // Lambert lobe: base_color (1 - metallic) (1 - F) / pi.
    vec3 diffuse;
    // (specular + diffuse) N.L: zero when the light is at or below the horizon.
    vec3 total;
    // dot(n, l) of the normalised vectors, before clamping.
    float n_dot_l_raw;
    // N.V as the terms use it (clamped to [MIN_N_DOT_V, 1]).
    float n_dot_v;
    // N.L as the terms use it (clamped to [0, 1]).
    float n_dot_l;
    // N.H, clamped to [0, 1].
    float n_dot_h;
    // V.H, clamped to [0, 1].
    float v_dot_h;
    // GGX alpha after clamping.
    float roughness;
};

// What the terms take from the surface and the viewer alone: computed once per pixel, so a
// loop over lights pays only for what each light changes.
struct BrdfSurface {
    vec3 n;
    vec3 v;
    vec3 f0;
    // base_color (1 - metallic) / pi: the Lambert lobe before Fresnel.
    vec3 diffuse_albedo;
    // GGX alpha after clamping, and its square clamped as the visibility term uses it.
    float roughness;
    float visibility_a2;
    float n_dot_v;
    // The view's half of the visibility term (see v_smith_ggx_correlated_view).
    float visibility_view;
};

// The surface with `base_color`, `metallic` and `perceptual_roughness` (each clamped to [0, 1],
// roughness to MIN_PERCEPTUAL_ROUGHNESS) at normal `n`, seen along `v` (need not be unit
// length). A zero-length `v` falls back to +Z, a zero-length `n` to `v` (a degenerate normal
// faces the viewer).
BrdfSurface brdf_surface(vec3 base_color, float metallic, float perceptual_roughness, vec3 n, vec3 v) {
    BrdfSurface s;
    s.v = brdf_safe_normalize(v, vec3(0.0, 0.0, 1.0));
    s.n = brdf_safe_normalize(n, s.v);
    float metal = clamp(metallic, 0.0, 1.0);
    vec3 albedo = clamp(base_color, 0.0, 1.0);
    // Dielectrics reflect 4% at normal incidence (Filament's default reflectance 0.5 gives
    // 0.16 * 0.5^2 = 0.04); metals reflect their base colour and have no diffuse lobe.
    s.f0 = mix(vec3(0.04), albedo, metal);
    s.diffuse_albedo = albedo * ((1.0 - metal) / BRDF_PI);
    float perceptual = clamp(perceptual_roughness, MIN_PERCEPTUAL_ROUGHNESS, 1.0);
    s.roughness = perceptual * perceptual;
    s.n_dot_v = clamp(dot(s.n, s.v), MIN_N_DOT_V, 1.0);
    float alpha = clamp(s.roughness, MIN_ROUGHNESS, 1.0);
    s.visibility_a2 = alpha * alpha;
    float nv = s.n_dot_v;
    s.visibility_view = sqrt((nv - s.visibility_a2 * nv) * nv + s.visibility_a2);
    return s;
}

// Every term for surface `s` lit from `l` (need not be unit length; zero length falls back to
// the normal, and l = -v, no half vector, to h = n).
BrdfTerms brdf_terms_at(BrdfSurface s, vec3 l) {
    BrdfTerms t;
    vec3 ln = brdf_safe_normalize(l, s.n);
    vec3 h = brdf_safe_normalize(s.v + ln, s.n);
    t.roughness = s.roughness;
    t.n_dot_l_raw = dot(s.n, ln);
    t.n_dot_v = s.n_dot_v;
    t.n_dot_l = clamp(t.n_dot_l_raw, 0.0, 1.0);
    t.n_dot_h = clamp(dot(s.n, h), 0.0, 1.0);
    t.v_dot_h = clamp(dot(s.v, h), 0.0, 1.0);
    vec3 nxh = cross(s.n, h);

    t.d = d_ggx_sin2(t.roughness, t.n_dot_h, dot(nxh, nxh));
    t.v = v_smith_ggx_correlated_view(s.visibility_a2, s.n_dot_v, s.visibility_view, t.n_dot_l);
    t.f = f_schlick(s.f0, t.v_dot_h);
    t.specular = t.d * t.v * t.f;
    // The light Fresnel reflects does not enter the diffuse lobe, and metals have none.
    t.diffuse = s.diffuse_albedo * (vec3(1.0) - t.f);
    // Every factor is finite, so the clamp to N.L = 0 yields exactly 0 below the horizon.
    t.total = (t.specular + t.diffuse) * t.n_dot_l;
    return t;
}

// Every term for a surface with `base_color`, `metallic` and `perceptual_roughness` at normal
// `n`, toward the viewer `v` and the light `l` (see brdf_surface and brdf_terms_at).
BrdfTerms brdf_terms(vec3 base_color, float metallic, float perceptual_roughness, vec3 n, vec3 v, vec3 l) {
    return brdf_terms_at(brdf_surface(base_color, metallic, perceptual_roughness, n, v), l);
}

// The BRDF times N.L for one light: multiply by the light's incoming radiance to get the
// reflected radiance. Zero when N.L <= 0; finite for every finite input (see brdf_terms).
vec3 brdf_direct(vec3 base_color, float metallic, float perceptual_roughness, vec3 n, vec3 v, vec3 l) {
    return brdf_terms(base_color, metallic, perceptual_roughness, n, v, l).total;
}

#endif
