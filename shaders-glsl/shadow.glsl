// Shadow-map lookups: normal offset growing as the light grazes the surface, samples outside the
// map lit, and a filter chosen per map.
#ifndef COAL_SHADOW_GLSL
#define COAL_SHADOW_GLSL

#define SHADOW_FILTER_OFF 0
#define SHADOW_FILTER_HW2X2 1
#define SHADOW_FILTER_PCF3X3 2
#define SHADOW_FILTER_PCF5X5 3
#define SHADOW_FILTER_POISSON16 4

// 16 points of a Poisson disk in the unit circle (minimum distance about 0.3).
const vec2 POISSON16[16] = vec2[](
    vec2(-0.94201624, -0.39906216), vec2(0.94558609, -0.76890725), vec2(-0.09418410, -0.92938870),
    vec2(0.34495938, 0.29387760), vec2(-0.91588581, 0.45771432), vec2(-0.81544232, -0.87912464),
    vec2(-0.38277543, 0.27676845), vec2(0.97484398, 0.75648379), vec2(0.44323325, -0.97511554),
    vec2(0.53742981, -0.47373420), vec2(-0.26496911, -0.41893023), vec2(0.79197514, 0.19090188),
    vec2(-0.24188840, 0.99706507), vec2(-0.81409955, 0.91437590), vec2(0.19984126, 0.78641367),
    vec2(0.14383161, -0.14100790));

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
    if (filter_mode == SHADOW_FILTER_PCF5X5) {
        // 4x4 bilinear-compare taps at half-texel offsets: each tap filters 2x2 texels, so the
        // 16 taps cover a 5x5 texel footprint with tent-like weights.
        for (int y = 0; y < 4; ++y) {
            for (int x = 0; x < 4; ++x) {
                sum += shadow_tap(index, vec3(uv + (vec2(x, y) - 1.5) * texel, ndc.z));
            }
        }
        return sum / 16.0;
    }
    if (filter_mode == SHADOW_FILTER_POISSON16) {
        // A fixed (not per-pixel rotated) disk of 2.5 texels: soft edges without noise, so
        // images stay deterministic for golden tests.
        for (int i = 0; i < 16; ++i) {
            sum += shadow_tap(index, vec3(uv + POISSON16[i] * 2.5 * texel, ndc.z));
        }
        return sum / 16.0;
    }
    for (int y = -1; y <= 1; ++y) {
        for (int x = -1; x <= 1; ++x) {
            sum += shadow_tap(index, vec3(uv + vec2(x, y) * texel, ndc.z));
        }
    }
    return sum / 9.0;
}

#endif
