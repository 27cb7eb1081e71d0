// Set 1 of the passes that draw meshes (forward, G-buffer): the material. Must match
// vk-backend/src/passes/forward.rs. The per-draw transforms are in instance.glsl.
#ifndef COAL_MATERIAL_GLSL
#define COAL_MATERIAL_GLSL

layout(set = 1, binding = 0) uniform sampler2D base_color_map;
layout(set = 1, binding = 1) uniform MaterialUniforms {
    vec4 base_color;
    // x: metallic, y: roughness, z: light model (0 PBR, 1 Blinn-Phong), w: 1 with a normal map
    vec4 params;
} material;
// Tangent-space normal map (linear RGB); a flat one when the material has none.
layout(set = 1, binding = 2) uniform sampler2D normal_map;

// The material's light model, or the frame's override (see frame.glsl).
int material_light_model() {
    return frame.light_count.z == 0u ? int(material.params.z + 0.5) : int(frame.light_count.z) - 1;
}

// The shading normal: the interpolated normal, bent by the normal map through the tangent frame
// when the material has one. A degenerate frame (no UVs, zero-scale draws) keeps the
// interpolated normal, so nothing divides by zero.
vec3 material_normal(vec3 normal, vec3 tangent, vec3 bitangent, vec2 uv) {
    float n2 = dot(normal, normal);
    vec3 n = n2 > 1e-20 ? normal * inversesqrt(n2) : vec3(0.0, 1.0, 0.0);
    if (material.params.w < 0.5) {
        return n;
    }
    float t2 = dot(tangent, tangent);
    float b2 = dot(bitangent, bitangent);
    if (t2 <= 1e-20 || b2 <= 1e-20) {
        return n;
    }
    vec3 m = texture(normal_map, uv).xyz * 2.0 - 1.0;
    vec3 bent = tangent * inversesqrt(t2) * m.x + bitangent * inversesqrt(b2) * m.y + n * m.z;
    float len2 = dot(bent, bent);
    return len2 > 1e-20 ? bent * inversesqrt(len2) : n;
}

#endif
