// Direct lighting (directional, point and spot lights) plus a hemisphere ambient term.
#ifndef COAL_LIGHTING_GLSL
#define COAL_LIGHTING_GLSL

// The most radiance one light brings to a point: a huge intensity near its light would
// otherwise overflow to infinity, and infinity times a zero cosine is NaN. Sums of thousands of
// lights times any BRDF value stay finite below it.
#define MAX_RADIANCE 1e20

// The largest half float: what the lit passes write at most into their HDR targets.
#define MAX_HDR 65504.0

// Normalises a vector that may have zero length (degenerate normals, zero scale) without NaN.
vec3 safe_normalize(vec3 v, vec3 fallback) {
    float len2 = dot(v, v);
    return len2 > 1e-20 ? v * inversesqrt(len2) : fallback;
}

// Blinn-Phong with a shininess derived from roughness (the inverse of roughness = sqrt(2/(n+2))).
vec3 blinn_phong(vec3 albedo, float roughness, vec3 n, vec3 v, vec3 l, vec3 radiance) {
    float n_dot_l = max(dot(n, l), 0.0);
    vec3 h = safe_normalize(l + v, n);
    float r = clamp(roughness, 0.045, 1.0);
    float shininess = 2.0 / (r * r * r * r) - 2.0;
    // Normalisation (n+8)/(8 pi) keeps the highlight's energy roughly constant across roughness.
    float spec = (shininess + 8.0) / 25.1327 * pow(max(dot(n, h), 0.0), shininess);
    vec3 diffuse = albedo / 3.14159265;
    return (diffuse + vec3(0.04) * spec) * radiance * n_dot_l;
}

// Inverse-square falloff with a smooth window that reaches zero at `range` (Karis 2013,
// "Real Shading in Unreal Engine 4"). Instead of his +1 in the denominator the distance is
// clamped to 1 cm, which keeps the inverse-square law exact beyond it and finite at it.
float distance_attenuation(float distance2, float range) {
    float ratio2 = distance2 / max(range * range, 1e-8);
    float window = clamp(1.0 - ratio2 * ratio2, 0.0, 1.0);
    return window * window / max(distance2, 1e-4);
}

// Smooth spot cone from cos(outer) (0) to cos(inner) (1).
float spot_attenuation(vec3 light_dir, vec3 to_surface, float cos_inner, float cos_outer) {
    float cd = dot(light_dir, to_surface);
    return smoothstep(cos_outer, max(cos_inner, cos_outer + 1e-4), cd);
}

// Direct light from `light` at `world_pos`: returns the incoming radiance and the unit vector
// toward the light in `l`.
vec3 incoming_light(Light light, vec3 world_pos, out vec3 l) {
    uint kind = uint(light.direction_kind.w + 0.5);
    if (kind == LIGHT_DIRECTIONAL) {
        l = -light.direction_kind.xyz;
        return min(light.radiance.rgb, vec3(MAX_RADIANCE));
    }
    vec3 to_light = light.position_range.xyz - world_pos;
    float d2 = dot(to_light, to_light);
    l = safe_normalize(to_light, vec3(0.0, 1.0, 0.0));
    float attenuation = distance_attenuation(d2, light.position_range.w);
    if (kind == LIGHT_SPOT) {
        attenuation *= spot_attenuation(light.direction_kind.xyz, -l, light.cone.x, light.cone.y);
    }
    return min(light.radiance.rgb * attenuation, vec3(MAX_RADIANCE));
}

vec3 hemisphere_ambient(vec3 albedo, vec3 n, vec3 sky, vec3 ground) {
    return albedo * mix(ground, sky, clamp(n.y * 0.5 + 0.5, 0.0, 1.0));
}

#endif
