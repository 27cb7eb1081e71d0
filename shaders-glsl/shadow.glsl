// Shadow lookups: a view's face (a point light's cube face by the direction), normal offset
// growing as the light grazes the surface, samples outside the face lit, and a filter chosen
// per view (off, hardware 2x2, PCF 3x3 and 5x5, Poisson 16, PCSS). Every view is a set of
// regions of one of two images: the sun's map or the shadow atlas (engine/src/plan/atlas.rs);
// taps stay inside their region, so neighbouring regions never bleed into each other.
#ifndef COAL_SHADOW_GLSL
#define COAL_SHADOW_GLSL

#include "shadow_math.glsl"

// The filters this variant of the shader contains, bit n for filter code n (shadow_math.glsl);
// 0: no shadow views at all. The renderer compiles one variant per set of filters a frame uses:
// a frame pays only for its lights' filters, where a run-time switch would not help on CPU
// devices (llvmpipe runs every branch of a condition it cannot prove uniform, which made the
// unused filters cost 20 times the lighting itself).
#ifndef COAL_SHADOW_FILTERS
#define COAL_SHADOW_FILTERS 63
#endif
#define SHADOW_HAS(f) ((COAL_SHADOW_FILTERS & (1 << (f))) != 0)

// One shadow view: vk-backend/src/passes/frame_set.rs, GpuShadowView.
struct ShadowView {
    // Clip-from-world of each face (depth 0..1, standard Z); single-face views use face 0.
    mat4 faces[SHADOW_FACES];
    // Each face's region of its image in uv: min.xy, max.xy.
    vec4 rects[SHADOW_FACES];
    // x: world size of one texel (orthographic) or per unit of distance (perspective),
    // y: normal offset in texels, z: 1 for perspective, w: filter (see shadow_math.glsl).
    vec4 params;
    // x: faces (1, or 6 for a point light), y: PCSS emitter size in face units (see
    // pcss_penumbra), z: near and w: far distance of perspective views.
    vec4 extra;
    // x: the image, 0 the sun's map and 1 the atlas.
    uvec4 map;
};

// A uniform block, not a storage buffer: CPU devices load uniform data far faster, and every
// lookup reads its view. vk-backend checks the device's uniform range holds it.
#define MAX_SHADOW_VIEWS 64
layout(std140, set = 0, binding = 11) uniform ShadowViews {
    ShadowView views[MAX_SHADOW_VIEWS];
} shadow_views;

// 16 Poisson taps of `radius` texels around `uv`, kept inside `tile`.
float shadow_poisson(sampler2DShadow map, vec2 uv, float depth, float radius, vec2 texel, vec4 tile) {
    float sum = 0.0;
    for (int i = 0; i < 16; ++i) {
        sum += texture(map, vec3(clamp(uv + POISSON16[i] * radius * texel, tile.xy, tile.zw), depth));
    }
    return sum / 16.0;
}

// PCF 3x3: the nine bilinear compares at whole-texel offsets around `uv`, as four compare
// gathers. Together the nine taps weigh a 4x4 block of texels by (1 - f, 1, 1, f) along each
// axis (f: where `uv` falls between texel centres), 9 in all; one gather reads 2x2 of them, so
// four read the block in 16 fetches where the taps take 36. Each gather sits on the corner of
// its 2x2 texels, clamped a hair inside `tile` so that none reads past the region.
float shadow_pcf3x3(sampler2DShadow map, vec2 uv, float depth, vec2 size, vec4 tile) {
    vec2 t = uv * size - 0.5;
    vec2 b = floor(t);
    vec2 f = t - b;
    vec2 texel = 1.0 / size;
    vec4 inside = tile + vec4(0.01, 0.01, -0.01, -0.01) * texel.xyxy;
    vec2 lo = clamp(b * texel, inside.xy, inside.zw);
    vec2 hi = clamp((b + 2.0) * texel, inside.xy, inside.zw);
    // A gather returns (x, y, z, w) = texels (i0, j1), (i1, j1), (i1, j0), (i0, j0).
    vec4 g00 = textureGather(map, lo, depth);
    vec4 g10 = textureGather(map, vec2(hi.x, lo.y), depth);
    vec4 g01 = textureGather(map, vec2(lo.x, hi.y), depth);
    vec4 g11 = textureGather(map, hi, depth);
    vec2 w0 = 1.0 - f;
    vec2 w3 = f;
    float sum = dot(vec4(w0.x, 1.0, 1.0, w0.x) * vec4(1.0, 1.0, w0.y, w0.y), g00);
    sum += dot(vec4(1.0, w3.x, w3.x, 1.0) * vec4(1.0, 1.0, w0.y, w0.y), g10);
    sum += dot(vec4(w0.x, 1.0, 1.0, w0.x) * vec4(w3.y, w3.y, 1.0, 1.0), g01);
    sum += dot(vec4(1.0, w3.x, w3.x, 1.0) * vec4(w3.y, w3.y, 1.0, 1.0), g11);
    return sum / 9.0;
}

// Fraction of light reaching `world_pos` (1 lit, 0 shadowed) in shadow view `index`, whose image
// `map` is bound through three samplers: comparing bilinearly, raw depth, comparing the nearest
// texel (the sun's map or the atlas: each call site names its image, so no lookup branches
// between the two, which CPU devices would run both sides of). `cubes`: the view may be a point
// light's (its face then depends on `l`, the unit vector toward the light).
float shadow_visibility(sampler2DShadow map, sampler2D map_depth, sampler2DShadow map_nearest, uint index,
                        bool cubes, vec3 world_pos, vec3 n, vec3 l) {
#if COAL_SHADOW_FILTERS == 0
    return 1.0;
#else
    if (index >= frame.shadows.x) {
        return 1.0;
    }
    vec4 params = shadow_views.views[index].params;
    vec4 extra = shadow_views.views[index].extra;
    bool cube = cubes && extra.x > 1.5;
    bool perspective = params.z > 0.5;
    int face = cube ? shadow_cube_face(-l) : 0;
    mat4 clip_from_world = shadow_views.views[index].faces[face];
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
    vec4 rect = shadow_views.views[index].rects[face];
    // Outside the face (or beyond its far plane) nothing was rendered: lit. So too in a face no
    // pass drew (no caster in its sight; its region is empty).
    if (any(lessThan(face_uv, vec2(0.0))) || any(greaterThan(face_uv, vec2(1.0))) || ndc.z > 1.0 ||
        rect.z <= rect.x) {
        return 1.0;
    }
    vec2 size = vec2(textureSize(map, 0));
    vec2 texel = 1.0 / size;
    vec2 uv = shadow_rect_uv(rect, face_uv);
    vec4 tile = shadow_rect_tile(rect, texel);
    int filter_mode = int(params.w + 0.5);
#if SHADOW_HAS(SHADOW_FILTER_OFF)
    if (filter_mode == SHADOW_FILTER_OFF) {
        // One nearest texel, compared: hard, aliased edges (the cheapest lookup).
        return texture(map_nearest, vec3(clamp(uv, tile.xy, tile.zw), ndc.z));
    }
#endif
#if SHADOW_HAS(SHADOW_FILTER_HW2X2)
    if (filter_mode == SHADOW_FILTER_HW2X2) {
        // The sampler compares with linear filtering: one tap is a 2x2 PCF in hardware.
        return texture(map, vec3(clamp(uv, tile.xy, tile.zw), ndc.z));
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
                sum += texture(map, vec3(at, ndc.z));
            }
        }
        return sum / 16.0;
    }
#endif
#if SHADOW_HAS(SHADOW_FILTER_POISSON16)
    if (filter_mode == SHADOW_FILTER_POISSON16) {
        // A fixed (not per-pixel rotated) disk of 2.5 texels: soft edges without noise, so
        // images stay deterministic for golden tests.
        return shadow_poisson(map, uv, ndc.z, 2.5, texel, tile);
    }
#endif
#if SHADOW_HAS(SHADOW_FILTER_PCSS)
    if (filter_mode == SHADOW_FILTER_PCSS) {
        // Blocker search over the widest penumbra a blocker at the near end could cast, then a
        // Poisson filter as wide as the penumbra of the average blocker.
        float face_texels = (rect.z - rect.x) * size.x;
        float search = clamp(pcss_penumbra(ndc.z, 0.0, perspective, extra) * face_texels, PCSS_MIN_TEXELS,
                             PCSS_MAX_TEXELS);
        float blockers = 0.0;
        float blocker_depth = 0.0;
        for (int i = 0; i < 16; ++i) {
            float d = textureLod(map_depth, clamp(uv + POISSON16[i] * search * texel, tile.xy, tile.zw), 0.0).r;
            if (d < ndc.z) {
                blockers += 1.0;
                blocker_depth += d;
            }
        }
        if (blockers == 0.0) {
            return 1.0;
        }
        float penumbra = pcss_penumbra(ndc.z, blocker_depth / blockers, perspective, extra) * face_texels;
        return shadow_poisson(map, uv, ndc.z, clamp(penumbra, PCSS_MIN_TEXELS, PCSS_MAX_TEXELS), texel, tile);
    }
#endif
#if SHADOW_HAS(SHADOW_FILTER_PCF3X3)
    return shadow_pcf3x3(map, uv, ndc.z, size, tile);
#else
    // A filter this variant was not built for: the nearest variant would be a bug upstream.
    return texture(map, vec3(clamp(uv, tile.xy, tile.zw), ndc.z));
#endif
#endif
}

#endif
