// Set 1 of the passes that draw meshes (forward, G-buffer): the material. Must match
// vk-backend/src/gpu_scene/materials.rs and vk-backend/src/passes/forward.rs. The per-draw
// transforms are in instance.glsl.
#ifndef COAL_MATERIAL_GLSL
#define COAL_MATERIAL_GLSL

// Texture slots, in the order of coal_engine::frame::TextureSlot.
#define SLOT_BASE_COLOR 0
#define SLOT_METALLIC_ROUGHNESS 1
#define SLOT_NORMAL 2
#define SLOT_OCCLUSION 3
#define SLOT_EMISSIVE 4

#define ALPHA_OPAQUE 0
#define ALPHA_MASK 1
#define ALPHA_BLEND 2

layout(set = 1, binding = 0) uniform sampler2D base_color_map;
layout(set = 1, binding = 1) uniform MaterialUniforms {
    vec4 base_color;
    // x: metallic, y: roughness, z: light model (0 PBR, 1 Blinn-Phong), w: normal scale
    vec4 params;
    // rgb: emissive factor, a: occlusion strength
    vec4 emissive;
    // x: alpha mode (ALPHA_*), y: the mask's cutoff
    vec4 alpha;
    // Per slot two rows of its UV transform; slots[2 * slot].w is its UV set (0 or 1), or -1
    // when the slot has no texture, so the lookup is skipped.
    vec4 slots[10];
} material;
// Tangent-space normal map (linear RGB); a flat one when the material has none.
layout(set = 1, binding = 2) uniform sampler2D normal_map;
// glTF's packing: roughness in G, metalness in B (linear).
layout(set = 1, binding = 3) uniform sampler2D metallic_roughness_map;
// Ambient occlusion in R (linear).
layout(set = 1, binding = 4) uniform sampler2D occlusion_map;
// Emitted colour (sRGB, decoded by the format).
layout(set = 1, binding = 5) uniform sampler2D emissive_map;

bool material_has(int slot) {
    return material.slots[2 * slot].w >= 0.0;
}

int material_alpha_mode() {
    return int(material.alpha.x + 0.5);
}

// The slot's texture coordinate: its UV set through its KHR_texture_transform.
vec2 material_uv(int slot, vec2 uv0, vec2 uv1) {
    vec4 r0 = material.slots[2 * slot];
    vec4 r1 = material.slots[2 * slot + 1];
    vec2 uv = r0.w > 0.5 ? uv1 : uv0;
    return vec2(dot(r0.xy, uv) + r0.z, dot(r1.xy, uv) + r1.z);
}

// What the vertex stage hands every mesh fragment shader.
struct SurfaceInputs {
    vec3 normal;
    vec3 tangent;
    vec3 bitangent;
    vec2 uv0;
    vec2 uv1;
    vec4 color;
};

// A shaded point's material, every texture applied.
struct Surface {
    vec4 base;
    float metallic;
    float roughness;
    vec3 n;
    // 1 leaves ambient light as it is.
    float occlusion;
    vec3 emissive;
};

// Base colour: factor times vertex colour times texture.
vec4 material_base_color(SurfaceInputs s) {
    vec4 base = material.base_color * s.color;
    if (material_has(SLOT_BASE_COLOR)) {
        base *= texture(base_color_map, material_uv(SLOT_BASE_COLOR, s.uv0, s.uv1));
    }
    return base;
}

// The shading normal: the interpolated normal, bent by the normal map (scaled as glTF's
// normalTexture.scale says) through the tangent frame when the material has one. A degenerate
// frame (no UVs, zero-scale draws) keeps the interpolated normal, so nothing divides by zero.
vec3 material_normal(SurfaceInputs s) {
    float n2 = dot(s.normal, s.normal);
    vec3 n = n2 > 1e-20 ? s.normal * inversesqrt(n2) : vec3(0.0, 1.0, 0.0);
    if (!material_has(SLOT_NORMAL)) {
        return n;
    }
    float t2 = dot(s.tangent, s.tangent);
    float b2 = dot(s.bitangent, s.bitangent);
    if (t2 <= 1e-20 || b2 <= 1e-20) {
        return n;
    }
    vec3 m = texture(normal_map, material_uv(SLOT_NORMAL, s.uv0, s.uv1)).xyz * 2.0 - 1.0;
    m.xy *= material.params.w;
    vec3 bent = s.tangent * inversesqrt(t2) * m.x + s.bitangent * inversesqrt(b2) * m.y + n * m.z;
    float len2 = dot(bent, bent);
    return len2 > 1e-20 ? bent * inversesqrt(len2) : n;
}

// Every texture of the material applied to the factors. `base` is material_base_color's.
Surface material_surface(SurfaceInputs s, vec4 base) {
    Surface o;
    o.base = base;
    o.metallic = material.params.x;
    o.roughness = material.params.y;
    if (material_has(SLOT_METALLIC_ROUGHNESS)) {
        vec4 mr = texture(metallic_roughness_map, material_uv(SLOT_METALLIC_ROUGHNESS, s.uv0, s.uv1));
        o.roughness *= mr.g;
        o.metallic *= mr.b;
    }
    o.metallic = clamp(o.metallic, 0.0, 1.0);
    o.roughness = clamp(o.roughness, 0.0, 1.0);
    o.n = material_normal(s);
    o.occlusion = 1.0;
    if (material_has(SLOT_OCCLUSION)) {
        float ao = texture(occlusion_map, material_uv(SLOT_OCCLUSION, s.uv0, s.uv1)).r;
        o.occlusion = clamp(1.0 + material.emissive.a * (ao - 1.0), 0.0, 1.0);
    }
    o.emissive = material.emissive.rgb;
    if (material_has(SLOT_EMISSIVE)) {
        o.emissive *= texture(emissive_map, material_uv(SLOT_EMISSIVE, s.uv0, s.uv1)).rgb;
    }
    return o;
}

layout(push_constant) uniform DrawConstants {
    mat4 model;
    // Columns of the cofactor of the model's upper 3x3: correct for non-uniform, zero and
    // negative scale, unlike the inverse transpose, which does not exist for zero scale.
    // normal_col0.w: 1 when the draw receives shadows.
    vec4 normal_col0;
    vec4 normal_col1;
    vec4 normal_col2;
} draw;

#endif
