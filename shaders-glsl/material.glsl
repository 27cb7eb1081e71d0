// Set 1 and the push constants of the passes that draw meshes (forward, G-buffer): the
// material and the per-draw transform. Must match vk-backend/src/passes/forward.rs.
#ifndef COAL_MATERIAL_GLSL
#define COAL_MATERIAL_GLSL

layout(set = 1, binding = 0) uniform sampler2D base_color_map;
layout(set = 1, binding = 1) uniform MaterialUniforms {
    vec4 base_color;
    // x: metallic, y: roughness, z: light model (0 PBR, 1 Blinn-Phong)
    vec4 params;
} material;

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
