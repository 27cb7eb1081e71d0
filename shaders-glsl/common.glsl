// Shared declarations of the forward pass: the per-frame uniforms, the material set and the
// per-draw push constants. Must match vk-backend/src/passes/forward.rs.
#ifndef COAL_COMMON_GLSL
#define COAL_COMMON_GLSL

#define MAX_LIGHTS 16
#define LIGHT_DIRECTIONAL 0u
#define LIGHT_POINT 1u
#define LIGHT_SPOT 2u

struct Light {
    // xyz: world position, w: range (distance where the light fades to zero).
    vec4 position_range;
    // xyz: unit direction the light travels, w: kind (LIGHT_*) as a float.
    vec4 direction_kind;
    // rgb: colour times intensity.
    vec4 radiance;
    // x: cos(inner cone), y: cos(outer cone), z: shadow map index (negative: none).
    vec4 cone;
};

#define MAX_SHADOWS 4

layout(set = 0, binding = 0) uniform FrameUniforms {
    mat4 view_proj;
    vec4 camera_pos;
    vec4 sky_ambient;
    vec4 ground_ambient;
    // x: number of lights in use.
    uvec4 light_count;
    Light lights[MAX_LIGHTS];
    // Clip-from-world of each shadow map (depth 0..1, standard Z).
    mat4 shadow_matrices[MAX_SHADOWS];
    // x: world size of one texel (orthographic) or per unit of distance (perspective),
    // y: normal offset in texels, z: 1 for perspective, w: filter (see shadow.glsl).
    vec4 shadow_params[MAX_SHADOWS];
} frame;

// Separate bindings, not an array: lavapipe cannot index sampler arrays dynamically.
layout(set = 0, binding = 1) uniform sampler2DShadow shadow_map0;
layout(set = 0, binding = 2) uniform sampler2DShadow shadow_map1;
layout(set = 0, binding = 3) uniform sampler2DShadow shadow_map2;
layout(set = 0, binding = 4) uniform sampler2DShadow shadow_map3;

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
