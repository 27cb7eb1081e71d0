// The arithmetic of shadow lookups, apart from the samplers so the shader tests can evaluate it
// (tests/shader_hard_cases.rs through shadow_test.comp): cube-face choice, atlas tiles, normal
// offset, depth linearisation and the PCSS penumbra. Every function is finite for every finite
// input, zero vectors and grazing light included.
#ifndef COAL_SHADOW_MATH_GLSL
#define COAL_SHADOW_MATH_GLSL

#define SHADOW_FILTER_OFF 0
#define SHADOW_FILTER_HW2X2 1
#define SHADOW_FILTER_PCF3X3 2
#define SHADOW_FILTER_PCF5X5 3
#define SHADOW_FILTER_POISSON16 4
#define SHADOW_FILTER_PCSS 5

// PCSS kernels (blocker search and filter) stay within this many texels: beyond it the taps
// would be too sparse to hide their pattern, and cube tiles have only a small guard band.
#define PCSS_MAX_TEXELS 12.0
#define PCSS_MIN_TEXELS 1.0

// 16 points of a Poisson disk in the unit circle (minimum distance about 0.3).
const vec2 POISSON16[16] = vec2[](
    vec2(-0.94201624, -0.39906216), vec2(0.94558609, -0.76890725), vec2(-0.09418410, -0.92938870),
    vec2(0.34495938, 0.29387760), vec2(-0.91588581, 0.45771432), vec2(-0.81544232, -0.87912464),
    vec2(-0.38277543, 0.27676845), vec2(0.97484398, 0.75648379), vec2(0.44323325, -0.97511554),
    vec2(0.53742981, -0.47373420), vec2(-0.26496911, -0.41893023), vec2(0.79197514, 0.19090188),
    vec2(-0.24188840, 0.99706507), vec2(-0.81409955, 0.91437590), vec2(0.19984126, 0.78641367),
    vec2(0.14383161, -0.14100790));

// The cube face a point light sees `light_to_surface` through: its major axis, +X, -X, +Y, -Y,
// +Z, -Z as 0..5 (engine/src/plan.rs CUBE_FACES). Ties and the zero vector pick the lower face.
int shadow_cube_face(vec3 light_to_surface) {
    vec3 a = abs(light_to_surface);
    if (a.x >= a.y && a.x >= a.z) {
        return light_to_surface.x >= 0.0 ? 0 : 1;
    }
    if (a.y >= a.z) {
        return light_to_surface.y >= 0.0 ? 2 : 3;
    }
    return light_to_surface.z >= 0.0 ? 4 : 5;
}

// Where `face_uv` (0..1 over the face) lies in the face's region `rect` (min.xy, max.xy in
// the image's uv).
vec2 shadow_rect_uv(vec4 rect, vec2 face_uv) {
    return mix(rect.xy, rect.zw, face_uv);
}

// The uv rectangle (min.xy, max.xy) filter taps in region `rect` are clamped to: the region
// shrunk by half a texel, so a bilinear compare never reads a neighbouring region.
vec4 shadow_rect_tile(vec4 rect, vec2 texel) {
    return vec4(rect.xy + 0.5 * texel, rect.zw - 0.5 * texel);
}

// Normal offset (Holbein 2011, "Stable shadows with normal offset"): the world distance to move
// the lookup along the normal, `texels` shadow texels of `texel_world` each, growing as the
// light grazes the surface (1 - N.L, at least 0.15 so lit-on faces keep a little) and bounded
// by `texels` texels so grazing light cannot push it through thin geometry.
float shadow_normal_offset(float texel_world, float texels, float n_dot_l) {
    float grazing = clamp(1.0 - clamp(n_dot_l, 0.0, 1.0), 0.15, 1.0);
    return max(texels, 0.0) * max(texel_world, 0.0) * grazing;
}

// Distance along the view axis of a perspective map's depth `d` (glam's perspective_rh:
// d = far (z - near) / ((far - near) z)); near at d = 0, far at d = 1, finite beyond.
float shadow_linear_depth(float d, float near, float far) {
    float n = max(near, 1e-6);
    float f = max(far, n * (1.0 + 1e-4));
    return n * f / max(f - clamp(d, 0.0, 1.0) * (f - n), n);
}

// PCSS penumbra width in face uv for a receiver at depth `receiver` and blockers at depth
// `blocker` (Fernando 2005, "Percentage-Closer Soft Shadows"): similar triangles between the
// emitter, the blocker and the receiver. Orthographic maps (a sun of angular size a): the
// width grows linearly with the depth gap, extra.y = depth range tan(a) / map width.
// Perspective maps (an emitter of size s): s (zr - zb) / zb at the receiver, over the map's
// width there, 2 tan(fov / 2) zr; extra.y = s / (2 tan(fov / 2)). Never negative.
float pcss_penumbra(float receiver, float blocker, bool perspective, vec4 extra) {
    if (!perspective) {
        return max(extra.y, 0.0) * max(receiver - blocker, 0.0);
    }
    float zr = shadow_linear_depth(receiver, extra.z, extra.w);
    float zb = shadow_linear_depth(blocker, extra.z, extra.w);
    return max(extra.y, 0.0) * max(zr - zb, 0.0) / (zb * zr);
}

#endif
