// Set 0 of the lit passes (forward and deferred lighting): the per-frame uniforms (camera,
// light counts, the froxel grid), the shadow images, and the lights, their culled lists and the
// shadow views (shadow.glsl) in storage buffers. Must match vk-backend/src/passes/frame_set.rs.
#ifndef COAL_FRAME_GLSL
#define COAL_FRAME_GLSL

// engine/src/plan/lights.rs: MAX_LIGHTS.
#define MAX_LIGHTS 4096
#define HEAD_LIGHTS 64u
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

#define SHADOW_FACES 6

layout(set = 0, binding = 0) uniform FrameUniforms {
    mat4 view_proj;
    vec4 camera_pos;
    // xyz: the unit direction the camera looks in (depth is measured along it).
    vec4 camera_forward;
    vec4 sky_ambient;
    vec4 ground_ambient;
    // rgb: the clear colour, where no surface was drawn.
    vec4 background;
    // x: number of lights in use, y: 1 for multiple-scattering energy compensation, z: the light
    // model every material uses (0: its own, 1: PBR, 2: Blinn-Phong), w: 1 when the sky pass
    // samples a skybox image.
    uvec4 light_count;
    // xyz: the froxel grid's tiles across, tiles down and depth slices (see clusters.glsl);
    // w: how many of the lights are directional (they come first).
    uvec4 clusters;
    // The grid's depth slicing: see cluster_slice.
    vec4 cluster_depth;
    // xy: the output's size in pixels.
    vec4 viewport;
    // x: shadow views in shadow_views (shadow.glsl), y: 1 when the first light has the sun's
    // shadow map (through view 0), z: point and spot lights with a shadow view (they come first
    // after the directional lights).
    uvec4 shadows;
    // The first HEAD_LIGHTS lights again: the loops over every light read them from here, which
    // CPU devices load far faster than frame_lights.
    Light head[HEAD_LIGHTS];
} frame;

// The directional light's shadow map and the atlas of every spot and point light's faces, each
// through a linear comparing sampler (one tap: a hardware 2x2 PCF), as raw depth (PCSS's blocker
// search) and through a nearest comparing sampler (shadow_filter=off).
layout(set = 0, binding = 1) uniform sampler2DShadow sun_shadow_map;
layout(set = 0, binding = 2) uniform sampler2D sun_shadow_depth;
layout(set = 0, binding = 3) uniform sampler2DShadow sun_shadow_nearest;
layout(set = 0, binding = 4) uniform sampler2DShadow shadow_atlas;
layout(set = 0, binding = 5) uniform sampler2D shadow_atlas_depth;
layout(set = 0, binding = 6) uniform sampler2DShadow shadow_atlas_nearest;
// The DFG table (vk-backend/src/dfg.rs): at (N.V, perceptual roughness), r = the GGX lobe's
// albedo for f0 = 0, g = for f0 = 1.
layout(set = 0, binding = 7) uniform sampler2D dfg_lut;

// The shaded lights: light_count.x of them, directional ones first, four texels each (the
// members of Light in order). Texel buffers, not storage buffers: CPU devices gather texels in
// one vector load but read a storage buffer lane by lane (vk-backend/src/resources/texel_buffer.rs).
layout(set = 0, binding = 8) uniform samplerBuffer frame_lights;
// What the light-culling pass wrote (light_cull.comp): a counter, then per cluster the offset
// and count of its point and spot lights in cluster_lights, and how many of them (the first)
// have a shadow view.
layout(set = 0, binding = 9) uniform usamplerBuffer cluster_grid;
// The clusters' lights, as indices into frame_lights.
layout(set = 0, binding = 10) uniform usamplerBuffer cluster_lights;

// Light i's position and range alone (its first texel).
vec4 light_position_range(uint i) {
    return texelFetch(frame_lights, 4 * int(i));
}

Light light_at(uint i) {
    int t = 4 * int(i);
    return Light(light_position_range(i), texelFetch(frame_lights, t + 1), texelFetch(frame_lights, t + 2),
                 texelFetch(frame_lights, t + 3));
}

// Cluster c's offset, light count and shadowed light count (after the grid's counter).
uvec4 cluster_cell(uint c) {
    return texelFetch(cluster_grid, int(c) + 1);
}

// The index of the light at position k of the culled lists.
uint cluster_light(uint k) {
    return texelFetch(cluster_lights, int(k)).x;
}

#endif
