// Set 0 of the lit passes (forward and deferred lighting): the per-frame uniforms (camera,
// lights, shadow matrices) and the shadow maps. Must match vk-backend/src/passes/forward.rs.
#ifndef COAL_FRAME_GLSL
#define COAL_FRAME_GLSL

#define MAX_LIGHTS 64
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
#define SHADOW_FACES 6

layout(set = 0, binding = 0) uniform FrameUniforms {
    mat4 view_proj;
    vec4 camera_pos;
    vec4 sky_ambient;
    vec4 ground_ambient;
    // rgb: the clear colour, where no surface was drawn.
    vec4 background;
    // x: number of lights in use, y: 1 for multiple-scattering energy compensation, z: the light
    // model every material uses (0: its own, 1: PBR, 2: Blinn-Phong), w: 1 when the sky pass
    // samples a skybox image.
    uvec4 light_count;
    Light lights[MAX_LIGHTS];
    // Clip-from-world of each face of each shadow map (depth 0..1, standard Z): map k, face f
    // at k * SHADOW_FACES + f; single-face maps use face 0.
    mat4 shadow_matrices[MAX_SHADOWS * SHADOW_FACES];
    // x: world size of one texel (orthographic) or per unit of distance (perspective),
    // y: normal offset in texels, z: 1 for perspective, w: filter (see shadow_math.glsl).
    vec4 shadow_params[MAX_SHADOWS];
    // x: faces (1, or 6 for a point light's atlas), y: PCSS emitter size in map units (see
    // pcss_penumbra), z: near and w: far distance of perspective maps.
    vec4 shadow_extra[MAX_SHADOWS];
    // The light each shadow map belongs to (an index into lights).
    uvec4 shadow_lights;
} frame;

// Separate bindings, not an array: lavapipe cannot index sampler arrays dynamically.
layout(set = 0, binding = 1) uniform sampler2DShadow shadow_map0;
layout(set = 0, binding = 2) uniform sampler2DShadow shadow_map1;
layout(set = 0, binding = 3) uniform sampler2DShadow shadow_map2;
layout(set = 0, binding = 4) uniform sampler2DShadow shadow_map3;
// The same maps through a non-comparing sampler: raw depth for PCSS's blocker search.
layout(set = 0, binding = 5) uniform sampler2D shadow_depth0;
layout(set = 0, binding = 6) uniform sampler2D shadow_depth1;
layout(set = 0, binding = 7) uniform sampler2D shadow_depth2;
layout(set = 0, binding = 8) uniform sampler2D shadow_depth3;
// The DFG table (vk-backend/src/dfg.rs): at (N.V, perceptual roughness), r = the GGX lobe's
// albedo for f0 = 0, g = for f0 = 1.
layout(set = 0, binding = 9) uniform sampler2D dfg_lut;

#endif
