// Shadow-map lookups: normal offset growing as the light grazes the surface, samples outside the
// map lit, and a filter chosen per map.
#ifndef COAL_SHADOW_GLSL
#define COAL_SHADOW_GLSL

#define SHADOW_FILTER_OFF 0
#define SHADOW_FILTER_HW2X2 1
#define SHADOW_FILTER_PCF3X3 2

float shadow_tap(int index, vec3 coord) {
    // Constant indices only (no dynamic sampler indexing on lavapipe).
    if (index == 0) return texture(shadow_map0, coord);
    if (index == 1) return texture(shadow_map1, coord);
    if (index == 2) return texture(shadow_map2, coord);
    return texture(shadow_map3, coord);
}

vec2 shadow_texel(int index) {
    if (index == 0) return 1.0 / vec2(textureSize(shadow_map0, 0));
    if (index == 1) return 1.0 / vec2(textureSize(shadow_map1, 0));
    if (index == 2) return 1.0 / vec2(textureSize(shadow_map2, 0));
    return 1.0 / vec2(textureSize(shadow_map3, 0));
}

// Fraction of light reaching `world_pos` (1 lit, 0 shadowed) from shadow map `index`.
float shadow_visibility(int index, vec3 world_pos, vec3 n, vec3 l) {
    vec4 params = frame.shadow_params[index];
    // Normal offset (Holbein 2011, "Stable shadows with normal offset"): move the lookup along
    // the normal by a few texels, more as N.L falls, clamped so grazing light cannot push it
    // through thin geometry. Perspective maps have texels that grow with distance.
    float n_dot_l = clamp(dot(n, l), 0.0, 1.0);
    vec4 clip0 = frame.shadow_matrices[index] * vec4(world_pos, 1.0);
    float texel_world = params.x * (params.z > 0.5 ? max(clip0.w, 0.0) : 1.0);
    float offset = params.y * texel_world * clamp(1.0 - n_dot_l, 0.15, 1.0);
    vec4 clip = frame.shadow_matrices[index] * vec4(world_pos + n * offset, 1.0);
    if (clip.w <= 1e-6) {
        return 1.0;
    }
    vec3 ndc = clip.xyz / clip.w;
    vec2 uv = ndc.xy * 0.5 + 0.5;
    // Outside the map (or beyond its far plane) nothing was rendered: lit.
    if (any(lessThan(uv, vec2(0.0))) || any(greaterThan(uv, vec2(1.0))) || ndc.z > 1.0) {
        return 1.0;
    }
    int filter_mode = int(params.w + 0.5);
    if (filter_mode == SHADOW_FILTER_OFF || filter_mode == SHADOW_FILTER_HW2X2) {
        // The sampler compares with linear filtering: one tap is a 2x2 PCF in hardware; "off"
        // uses the same tap (a nearest-compare sampler would need its own binding).
        return shadow_tap(index, vec3(uv, ndc.z));
    }
    vec2 texel = shadow_texel(index);
    float sum = 0.0;
    for (int y = -1; y <= 1; ++y) {
        for (int x = -1; x <= 1; ++x) {
            sum += shadow_tap(index, vec3(uv + vec2(x, y) * texel, ndc.z));
        }
    }
    return sum / 9.0;
}

#endif
