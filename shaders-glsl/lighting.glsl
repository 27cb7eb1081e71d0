// Direct lighting for one directional light plus a hemisphere ambient term.
#ifndef COAL_LIGHTING_GLSL
#define COAL_LIGHTING_GLSL

// Normalises a vector that may have zero length (degenerate normals, zero scale) without NaN.
vec3 safe_normalize(vec3 v, vec3 fallback) {
    float len2 = dot(v, v);
    return len2 > 1e-20 ? v * inversesqrt(len2) : fallback;
}

// Blinn-Phong with a shininess derived from roughness (the inverse of roughness = sqrt(2/(n+2))).
vec3 shade_directional(vec3 albedo, float roughness, vec3 n, vec3 v, vec3 l, vec3 radiance) {
    float n_dot_l = max(dot(n, l), 0.0);
    vec3 h = safe_normalize(l + v, n);
    float r = clamp(roughness, 0.045, 1.0);
    float shininess = 2.0 / (r * r * r * r) - 2.0;
    // Normalisation (n+8)/(8 pi) keeps the highlight's energy roughly constant across roughness.
    float spec = (shininess + 8.0) / 25.1327 * pow(max(dot(n, h), 0.0), shininess);
    vec3 diffuse = albedo / 3.14159265;
    return (diffuse + vec3(0.04) * spec) * radiance * n_dot_l;
}

vec3 hemisphere_ambient(vec3 albedo, vec3 n, vec3 sky, vec3 ground) {
    return albedo * mix(ground, sky, clamp(n.y * 0.5 + 0.5, 0.0, 1.0));
}

#endif
