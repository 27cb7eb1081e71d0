// The G-buffer's normal target (RGBA16F): xyz the unit world normal, w the perceptual
// roughness in [0, 1] plus 2 when the surface receives no shadows plus 4 for the Blinn-Phong
// light model. gbuffer.frag packs, deferred_lighting.frag unpacks; shadow_test.comp checks the
// round trip through half floats (w in [4, 8) keeps roughness to 1/256).
#ifndef COAL_PACKING_GLSL
#define COAL_PACKING_GLSL

vec4 pack_gbuffer_normal(vec3 n, float roughness, bool receives_shadows, bool blinn_phong) {
    float len2 = dot(n, n);
    // A zero or non-finite normal (a zero-scale draw) packs as up: finite, and lit from above.
    vec3 unit = len2 > 1e-20 && len2 < 1e30 ? n * inversesqrt(len2) : vec3(0.0, 1.0, 0.0);
    float flags = (receives_shadows ? 0.0 : 2.0) + (blinn_phong ? 4.0 : 0.0);
    return vec4(unit, clamp(roughness, 0.0, 1.0) + flags);
}

// The surface unpack_gbuffer_normal returns.
struct GBufferSurface {
    vec3 n;
    float roughness;
    bool receives_shadows;
    bool blinn_phong;
};

GBufferSurface unpack_gbuffer_normal(vec4 packed) {
    GBufferSurface s;
    float w = packed.w;
    s.blinn_phong = w >= 3.5;
    w -= s.blinn_phong ? 4.0 : 0.0;
    s.receives_shadows = w < 1.5;
    w -= s.receives_shadows ? 0.0 : 2.0;
    s.roughness = clamp(w, 0.0, 1.0);
    float len2 = dot(packed.xyz, packed.xyz);
    s.n = len2 > 1e-20 ? packed.xyz * inversesqrt(len2) : vec3(0.0, 1.0, 0.0);
    return s;
}

#endif
