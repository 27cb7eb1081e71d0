// The direct and ambient lighting of one surface point: the same code for the forward pass and
// the deferred lighting pass, so both paths give the same image.
#ifndef COAL_SHADING_GLSL
#define COAL_SHADING_GLSL

#include "frame.glsl"
#include "lighting.glsl"
#include "brdf.glsl"
#include "dfg.glsl"
#include "shadow.glsl"

#define LIGHT_MODEL_PBR 0
#define LIGHT_MODEL_BLINN_PHONG 1

// `light_model`: LIGHT_MODEL_PBR (Cook-Torrance GGX, see brdf.glsl) or LIGHT_MODEL_BLINN_PHONG.
// `occlusion` (1: none) darkens the ambient light only; direct light has its shadows.
vec3 shade_surface(vec3 albedo, float metallic, float roughness, int light_model, vec3 n, vec3 world_pos,
                   bool receives_shadows, float occlusion) {
    vec3 v = safe_normalize(frame.camera_pos.xyz - world_pos, n);
    float m = clamp(metallic, 0.0, 1.0);
    vec3 f0 = mix(vec3(0.04), clamp(albedo, 0.0, 1.0), m);
    // The lobe's albedo at this view and roughness (the table generated at start-up), and the
    // energy the single-scattering lobe loses, given back when compensation is on.
    float n_dot_v = clamp(dot(n, v), MIN_N_DOT_V, 1.0);
    vec2 dfg = textureLod(dfg_lut, dfg_lut_uv(n_dot_v, roughness, vec2(textureSize(dfg_lut, 0))), 0.0).rg;
    vec3 compensation = frame.light_count.y != 0u ? dfg_energy_compensation(f0, dfg) : vec3(1.0);
    vec3 color = vec3(0.0);
    // Shadows first, map by map with constant indices (see shadow_visibilities), then every
    // light picks its map's value.
    float visibility[MAX_SHADOWS];
    shadow_visibilities(world_pos, n, visibility);
    uint count = min(frame.light_count.x, uint(MAX_LIGHTS));
    for (uint i = 0u; i < count; ++i) {
        vec3 l;
        vec3 radiance = incoming_light(frame.lights[i], world_pos, l);
        int shadow = int(frame.lights[i].cone.z);
        if (shadow >= 0 && shadow < MAX_SHADOWS && receives_shadows) {
            radiance *= visibility[shadow];
        }
        if (light_model == LIGHT_MODEL_BLINN_PHONG) {
            color += blinn_phong(albedo, roughness, n, v, l, radiance);
        } else {
            BrdfTerms t = brdf_terms(albedo, metallic, roughness, n, v, l);
            color += (t.specular * compensation + t.diffuse) * t.n_dot_l * radiance;
        }
    }
    if (light_model == LIGHT_MODEL_BLINN_PHONG) {
        return color + occlusion * hemisphere_ambient(albedo, n, frame.sky_ambient.rgb, frame.ground_ambient.rgb);
    }
    // Ambient for PBR: the diffuse part of the hemisphere light, which metals do not have, and
    // its specular reflection scaled by the lobe's albedo for this f0 (the split sum, with the
    // hemisphere's colour along the reflection standing in for a prefiltered environment).
    vec3 r = reflect(-v, n);
    vec3 diffuse = hemisphere_ambient(albedo * (1.0 - m), n, frame.sky_ambient.rgb, frame.ground_ambient.rgb);
    vec3 environment = mix(frame.ground_ambient.rgb, frame.sky_ambient.rgb, clamp(r.y * 0.5 + 0.5, 0.0, 1.0));
    vec3 specular = mix(vec3(dfg.x), vec3(dfg.y), f0) * compensation * environment;
    return color + occlusion * (diffuse + specular);
}

#endif
