// The direct and ambient lighting of one surface point: the same code for the forward pass and
// the deferred lighting pass, so both paths give the same image.
#ifndef COAL_SHADING_GLSL
#define COAL_SHADING_GLSL

#include "frame.glsl"
#include "lighting.glsl"
#include "brdf.glsl"
#include "dfg.glsl"
#include "shadow.glsl"
#include "clusters.glsl"

// How shade_surface loops over lights (vk-backend's lit variant): 0, not at all (no light
// reaches the view); 1, over every light; 2, over the directional lights and then the lights
// the culling pass listed for the pixel's cluster.
#ifndef COAL_LIGHT_LOOP
#define COAL_LIGHT_LOOP 1
#endif

// The cluster of the pixel at `pixel` (framebuffer coordinates) showing `world_pos`.
uint cluster_index(vec2 pixel, vec3 world_pos) {
    uvec3 dims = max(frame.clusters.xyz, uvec3(1u));
    vec2 tile = floor(pixel / frame.viewport.xy * vec2(dims.xy));
    uvec2 t = min(uvec2(max(tile, vec2(0.0))), dims.xy - 1u);
    float z = dot(world_pos - frame.camera_pos.xyz, frame.camera_forward.xyz);
    uint slice = cluster_slice(z, frame.cluster_depth, dims.z);
    return (slice * dims.y + t.y) * dims.x + t.x;
}

// Adds what lights `begin` to `end` (uniform bounds) bring through `shade`, reading the first
// HEAD_LIGHTS from the frame uniforms and the rest from the light buffer.
#define SHADE_LIGHTS(begin, end, shade)                                   \
    for (uint i = (begin); i < min((end), HEAD_LIGHTS); ++i) {             \
        color += shade(frame.head[i], surface, compensation);             \
    }                                                                     \
    for (uint i = max((begin), HEAD_LIGHTS); i < (end); ++i) {             \
        color += shade(light_at(i), surface, compensation);                \
    }

// Adds what the lights at positions `begin` to `end` of cluster `cell`'s list bring through
// `shade`, 32 at a time: first which of them reach the point at all (one texel each), then only
// those, in list order. CPU devices run a loop body for every lane until the last lane is
// done, so a light out of reach must not enter the shading loop; it would add exactly nothing
// (distance_attenuation is 0 from its range on; the test keeps a hair more). Like SHADE_LIGHTS
// it adds to the enclosing `color` and reads `surface`, `compensation`, `count` and `world_pos`.
#define SHADE_REACHING(cell, begin, end, shade)                                                  \
    for (uint base = (begin); base < (end); base += 32u) {                                      \
        uint n = min((end) - base, 32u);                                                        \
        uint reaching = 0u;                                                                     \
        for (uint k = 0u; k < n; ++k) {                                                         \
            vec4 at = light_position_range(min(cluster_light((cell).x + base + k), count - 1u)); \
            vec3 d = at.xyz - world_pos;                                                        \
            reaching |= dot(d, d) < max(at.w * at.w, 1e-8) * 1.0001 ? 1u << k : 0u;             \
        }                                                                                       \
        while (reaching != 0u) {                                                                \
            uint k = uint(findLSB(reaching));                                                   \
            reaching &= reaching - 1u;                                                          \
            Light light = light_at(min(cluster_light((cell).x + base + k), count - 1u));        \
            color += shade(light, surface, compensation);                                       \
        }                                                                                       \
    }

#define LIGHT_MODEL_PBR 0
#define LIGHT_MODEL_BLINN_PHONG 1

// The light models the pass's surfaces use (vk-backend's lit variant): 1, PBR only; 2,
// Blinn-Phong only; 3, either, per pixel. CPU devices run both sides of a branch: a pass that
// shades one model should carry only its code.
#ifndef COAL_LIGHT_MODELS
#define COAL_LIGHT_MODELS 3
#endif

bool is_blinn_phong(int light_model) {
#if COAL_LIGHT_MODELS == 1
    return false;
#elif COAL_LIGHT_MODELS == 2
    return true;
#else
    return light_model == LIGHT_MODEL_BLINN_PHONG;
#endif
}

// The debug view's colour for a pixel that loops over `lights` lights: dark blue for none,
// then blue, cyan, green, yellow and red at 64 or more, dimmed by the surface's facing so
// shapes stay readable.
vec3 lights_heat(uint lights, vec3 n, vec3 v) {
    float t = clamp(sqrt(float(lights) / 64.0), 0.0, 1.0);
    vec3 heat = clamp(vec3(4.0 * t - 2.0, 2.0 - abs(4.0 * t - 2.0), 2.0 - 4.0 * t), 0.0, 1.0);
    heat = lights == 0u ? vec3(0.0, 0.0, 0.15) : heat;
    return heat * (0.5 + 0.5 * clamp(dot(n, v), 0.0, 1.0));
}

// What shade_surface knows of the point it shades.
struct ShadedPoint {
    vec3 albedo;
    float metallic;
    float roughness;
    int light_model;
    vec3 n;
    vec3 v;
    vec3 world_pos;
    bool receives_shadows;
    // What the PBR terms take from the surface and the view, once for all lights.
    BrdfSurface brdf;
};

// The light of `radiance` arriving along `l` that `p` reflects toward the eye.
vec3 reflected(ShadedPoint p, vec3 l, vec3 radiance, vec3 compensation) {
    if (is_blinn_phong(p.light_model)) {
        return blinn_phong(p.albedo, p.roughness, p.n, p.v, l, radiance);
    }
    BrdfTerms t = brdf_terms_at(p.brdf, l);
    return (t.specular * compensation + t.diffuse) * t.n_dot_l * radiance;
}

// What `light` adds at `p`, without a shadow lookup.
vec3 light_unshadowed(Light light, ShadedPoint p, vec3 compensation) {
    vec3 l;
    vec3 radiance = incoming_light(light, p.world_pos, l);
    return reflected(p, l, radiance, compensation);
}

#if COAL_SHADOW_FILTERS != 0
// What the first light adds at `p` through the sun's shadow map (it is directional; its copy in
// the frame uniforms is read). Its view is the first (frame.shadows.y says so): a constant
// index lets CPU devices load the view once for all pixels instead of gathering it per pixel.
vec3 light_sun(ShadedPoint p, vec3 compensation) {
    Light light = frame.head[0];
    vec3 l;
    vec3 radiance = incoming_light(light, p.world_pos, l);
    if (p.receives_shadows) {
        radiance *= shadow_visibility(sun_shadow_map, sun_shadow_depth, sun_shadow_nearest, 0u, false, p.world_pos, p.n, l);
    }
    return reflected(p, l, radiance, compensation);
}

// What `light` adds at `p` through its regions of the shadow atlas.
vec3 light_atlas(Light light, ShadedPoint p, vec3 compensation) {
    vec3 l;
    vec3 radiance = incoming_light(light, p.world_pos, l);
    if (p.receives_shadows) {
        uint view = uint(max(light.cone.z, 0.0));
        radiance *= shadow_visibility(shadow_atlas, shadow_atlas_depth, shadow_atlas_nearest, view, true, p.world_pos, p.n, l);
    }
    return reflected(p, l, radiance, compensation);
}
#endif

// `light_model`: LIGHT_MODEL_PBR (Cook-Torrance GGX, see brdf.glsl) or LIGHT_MODEL_BLINN_PHONG.
// `occlusion` (1: none) darkens the ambient light only; direct light has its shadows. `pixel`:
// where in the framebuffer the point shows (its cluster).
vec3 shade_surface(vec3 albedo, float metallic, float roughness, int light_model, vec3 n, vec3 world_pos,
                   bool receives_shadows, float occlusion, vec2 pixel) {
    vec3 v = safe_normalize(frame.camera_pos.xyz - world_pos, n);
    float m = clamp(metallic, 0.0, 1.0);
    vec3 f0 = mix(vec3(0.04), clamp(albedo, 0.0, 1.0), m);
    // The lobe's albedo at this view and roughness (the table generated at start-up), and the
    // energy the single-scattering lobe loses, given back when compensation is on.
    float n_dot_v = clamp(dot(n, v), MIN_N_DOT_V, 1.0);
    vec2 dfg = textureLod(dfg_lut, dfg_lut_uv(n_dot_v, roughness, vec2(textureSize(dfg_lut, 0))), 0.0).rg;
    vec3 compensation = frame.light_count.y != 0u ? dfg_energy_compensation(f0, dfg) : vec3(1.0);
    vec3 color = vec3(0.0);
    ShadedPoint surface = ShadedPoint(albedo, metallic, roughness, light_model, n, v, world_pos, receives_shadows,
                                      brdf_surface(albedo, metallic, roughness, n, v));
    uint looped = 0u;
#if COAL_LIGHT_LOOP != 0
    uint count = min(frame.light_count.x, uint(MAX_LIGHTS));
    uint directional = min(frame.clusters.w, count);
    // Lights with a shadow view come first in each group and get their own loops, so lights
    // without one never pay for the lookup (CPU devices run both sides of a branch).
    uint first = 0u;
#if COAL_SHADOW_FILTERS != 0
    if (frame.shadows.y != 0u && directional > 0u) {
        color += light_sun(surface, compensation);
        first = 1u;
        looped += 1u;
    }
#endif
    SHADE_LIGHTS(first, directional, light_unshadowed)
    looped += directional - first;
#if COAL_LIGHT_LOOP == 2
    // The cluster's lights: ascending indices, so the sum runs in the same order as over every
    // light.
    uvec4 cell = cluster_cell(cluster_index(pixel, world_pos));
#if COAL_SHADOW_FILTERS != 0
    // Not through SHADE_REACHING: on lavapipe the shadow lookups cost more inside its
    // divergent loop than the pixels out of reach save.
    for (uint k = 0u; k < cell.z; ++k) {
        color += light_atlas(light_at(min(cluster_light(cell.x + k), count - 1u)), surface, compensation);
    }
    uint unshadowed = cell.z;
#else
    uint unshadowed = 0u;
#endif
    SHADE_REACHING(cell, unshadowed, cell.y, light_unshadowed)
    looped += cell.y;
#else
    uint shadowed_end = min(directional + frame.shadows.z, count);
#if COAL_SHADOW_FILTERS != 0
    SHADE_LIGHTS(directional, shadowed_end, light_atlas)
    uint unshadowed = shadowed_end;
#else
    uint unshadowed = directional;
#endif
    SHADE_LIGHTS(unshadowed, count, light_unshadowed)
    looped += count - directional;
#endif
#endif
#ifdef COAL_DEBUG_CLUSTERS
    return lights_heat(looped, n, v);
#endif
    if (is_blinn_phong(light_model)) {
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
