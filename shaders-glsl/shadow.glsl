// Shadow-map lookups: the face of a point light's atlas, normal offset growing as the light
// grazes the surface, samples outside the map lit, and a filter chosen per map (off, hardware
// 2x2, PCF 3x3 and 5x5, Poisson 16, PCSS).
#ifndef COAL_SHADOW_GLSL
#define COAL_SHADOW_GLSL

#include "shadow_math.glsl"

// The filters this variant of the shader contains, bit n for filter code n (shadow_math.glsl);
// 0: no shadow maps at all. The renderer compiles one variant per set of filters a frame uses:
// a frame pays only for its lights' filters, where a run-time switch would not help on CPU
// devices (llvmpipe runs every branch of a condition it cannot prove uniform, which made the
// unused filters cost 20 times the lighting itself).
#ifndef COAL_SHADOW_FILTERS
#define COAL_SHADOW_FILTERS 63
#endif
#define SHADOW_HAS(f) ((COAL_SHADOW_FILTERS & (1 << (f))) != 0)
// How many shadow maps this variant reads (0..MAX_SHADOWS): each is looked up once per pixel
// with a constant index, so the sampler choice folds away at compile time.
#ifndef COAL_SHADOW_MAPS
#define COAL_SHADOW_MAPS MAX_SHADOWS
#endif

float shadow_tap(int index, vec3 coord) {
    // Constant indices only (no dynamic sampler indexing on lavapipe).
    if (index == 0) return texture(shadow_map0, coord);
    if (index == 1) return texture(shadow_map1, coord);
    if (index == 2) return texture(shadow_map2, coord);
    return texture(shadow_map3, coord);
}

float shadow_depth(int index, vec2 uv) {
    if (index == 0) return textureLod(shadow_depth0, uv, 0.0).r;
    if (index == 1) return textureLod(shadow_depth1, uv, 0.0).r;
    if (index == 2) return textureLod(shadow_depth2, uv, 0.0).r;
    return textureLod(shadow_depth3, uv, 0.0).r;
}

vec2 shadow_size(int index) {
    if (index == 0) return vec2(textureSize(shadow_map0, 0));
    if (index == 1) return vec2(textureSize(shadow_map1, 0));
    if (index == 2) return vec2(textureSize(shadow_map2, 0));
    return vec2(textureSize(shadow_map3, 0));
}

// 16 Poisson taps of `radius` texels around `uv`, kept inside `tile`.
float shadow_poisson(int index, vec2 uv, float depth, float radius, vec2 texel, vec4 tile) {
    float sum = 0.0;
    for (int i = 0; i < 16; ++i) {
        sum += shadow_tap(index, vec3(clamp(uv + POISSON16[i] * radius * texel, tile.xy, tile.zw), depth));
    }
    return sum / 16.0;
}

// Fraction of light reaching `world_pos` (1 lit, 0 shadowed) from shadow map `index`; `l` is
// the unit vector toward the light.
float shadow_visibility(int index, vec3 world_pos, vec3 n, vec3 l) {
#if COAL_SHADOW_FILTERS == 0
    return 1.0;
#else
    vec4 params = frame.shadow_params[index];
    vec4 extra = frame.shadow_extra[index];
    bool cube = extra.x > 1.5;
    bool perspective = params.z > 0.5;
    int face = cube ? shadow_cube_face(-l) : 0;
    mat4 clip_from_world = frame.shadow_matrices[index * SHADOW_FACES + face];
    // Perspective maps have texels that grow with distance.
    vec4 clip0 = clip_from_world * vec4(world_pos, 1.0);
    float texel_world = params.x * (perspective ? max(clip0.w, 0.0) : 1.0);
    float offset = shadow_normal_offset(texel_world, params.y, dot(n, l));
    vec4 clip = clip_from_world * vec4(world_pos + n * offset, 1.0);
    if (clip.w <= 1e-6) {
        return 1.0;
    }
    vec3 ndc = clip.xyz / clip.w;
    vec2 face_uv = ndc.xy * 0.5 + 0.5;
    // Outside the map (or beyond its far plane) nothing was rendered: lit.
    if (any(lessThan(face_uv, vec2(0.0))) || any(greaterThan(face_uv, vec2(1.0))) || ndc.z > 1.0) {
        return 1.0;
    }
    vec2 size = shadow_size(index);
    vec2 texel = 1.0 / size;
    vec2 uv = shadow_atlas_uv(face, cube, face_uv);
    vec4 tile = shadow_tile(face, cube, texel);
    int filter_mode = int(params.w + 0.5);
#if SHADOW_HAS(SHADOW_FILTER_OFF) || SHADOW_HAS(SHADOW_FILTER_HW2X2)
    if (filter_mode == SHADOW_FILTER_OFF || filter_mode == SHADOW_FILTER_HW2X2) {
        // The sampler compares with linear filtering: one tap is a 2x2 PCF in hardware; "off"
        // uses the same tap (a nearest-compare sampler would need its own binding).
        return shadow_tap(index, vec3(clamp(uv, tile.xy, tile.zw), ndc.z));
    }
#endif
    float sum = 0.0;
#if SHADOW_HAS(SHADOW_FILTER_PCF5X5)
    if (filter_mode == SHADOW_FILTER_PCF5X5) {
        // 4x4 bilinear-compare taps at half-texel offsets: each tap filters 2x2 texels, so the
        // 16 taps cover a 5x5 texel footprint with tent-like weights.
        for (int y = 0; y < 4; ++y) {
            for (int x = 0; x < 4; ++x) {
                vec2 at = clamp(uv + (vec2(x, y) - 1.5) * texel, tile.xy, tile.zw);
                sum += shadow_tap(index, vec3(at, ndc.z));
            }
        }
        return sum / 16.0;
    }
#endif
#if SHADOW_HAS(SHADOW_FILTER_POISSON16)
    if (filter_mode == SHADOW_FILTER_POISSON16) {
        // A fixed (not per-pixel rotated) disk of 2.5 texels: soft edges without noise, so
        // images stay deterministic for golden tests.
        return shadow_poisson(index, uv, ndc.z, 2.5, texel, tile);
    }
#endif
#if SHADOW_HAS(SHADOW_FILTER_PCSS)
    if (filter_mode == SHADOW_FILTER_PCSS) {
        // Blocker search over the widest penumbra a blocker at the near end could cast, then a
        // Poisson filter as wide as the penumbra of the average blocker.
        float face_texels = cube ? size.x / 3.0 : size.x;
        float search = clamp(pcss_penumbra(ndc.z, 0.0, perspective, extra) * face_texels, PCSS_MIN_TEXELS,
                             PCSS_MAX_TEXELS);
        float blockers = 0.0;
        float blocker_depth = 0.0;
        for (int i = 0; i < 16; ++i) {
            float d = shadow_depth(index, clamp(uv + POISSON16[i] * search * texel, tile.xy, tile.zw));
            if (d < ndc.z) {
                blockers += 1.0;
                blocker_depth += d;
            }
        }
        if (blockers == 0.0) {
            return 1.0;
        }
        float penumbra = pcss_penumbra(ndc.z, blocker_depth / blockers, perspective, extra) * face_texels;
        return shadow_poisson(index, uv, ndc.z, clamp(penumbra, PCSS_MIN_TEXELS, PCSS_MAX_TEXELS), texel, tile);
    }
#endif
#if SHADOW_HAS(SHADOW_FILTER_PCF3X3)
    for (int y = -1; y <= 1; ++y) {
        for (int x = -1; x <= 1; ++x) {
            sum += shadow_tap(index, vec3(clamp(uv + vec2(x, y) * texel, tile.xy, tile.zw), ndc.z));
        }
    }
    return sum / 9.0;
#else
    // A filter this variant was not built for: the nearest variant would be a bug upstream.
    return shadow_tap(index, vec3(clamp(uv, tile.xy, tile.zw), ndc.z));
#endif
#endif
}

// Visibility of `world_pos` from shadow map `index` (a constant at every call site), for the
// light the map belongs to: 1 when the map has no light.
float shadow_of_map(int index, vec3 world_pos, vec3 n) {
    uint light_index = frame.shadow_lights[index];
    if (light_index >= uint(MAX_LIGHTS)) {
        return 1.0;
    }
    Light light = frame.lights[light_index];
    vec3 l = uint(light.direction_kind.w + 0.5) == LIGHT_DIRECTIONAL
        ? -light.direction_kind.xyz
        : safe_normalize(light.position_range.xyz - world_pos, vec3(0.0, 1.0, 0.0));
    return shadow_visibility(index, world_pos, n, l);
}

// Every map's visibility at `world_pos`, indexed like the maps; 1 past COAL_SHADOW_MAPS.
void shadow_visibilities(vec3 world_pos, vec3 n, out float visibility[MAX_SHADOWS]) {
    for (int k = 0; k < MAX_SHADOWS; ++k) {
        visibility[k] = 1.0;
    }
#if COAL_SHADOW_MAPS > 0 && COAL_SHADOW_FILTERS != 0
    visibility[0] = shadow_of_map(0, world_pos, n);
#endif
#if COAL_SHADOW_MAPS > 1 && COAL_SHADOW_FILTERS != 0
    visibility[1] = shadow_of_map(1, world_pos, n);
#endif
#if COAL_SHADOW_MAPS > 2 && COAL_SHADOW_FILTERS != 0
    visibility[2] = shadow_of_map(2, world_pos, n);
#endif
#if COAL_SHADOW_MAPS > 3 && COAL_SHADOW_FILTERS != 0
    visibility[3] = shadow_of_map(3, world_pos, n);
#endif
}

#endif
