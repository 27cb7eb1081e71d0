#version 450
#include "frame.glsl"
#include "shading.glsl"
#include "packing.glsl"

layout(location = 0) in vec2 in_uv;
layout(location = 0) out vec4 out_color;

layout(set = 1, binding = 0) uniform sampler2D gbuffer_albedo;
layout(set = 1, binding = 1) uniform sampler2D gbuffer_normal;
layout(set = 1, binding = 2) uniform sampler2D gbuffer_depth;
#ifdef COAL_GBUFFER_EMISSION
// rgb: emitted radiance, a: ambient occlusion (see gbuffer.frag).
layout(set = 1, binding = 3) uniform sampler2D gbuffer_emission;
#endif

layout(push_constant) uniform LightingConstants {
    // Inverse of the camera's clip-from-world: reconstructs positions from depth.
    mat4 world_from_clip;
} pc;

void main() {
    // Texel-exact reads: the G-buffer and this pass have the same size.
    ivec2 texel = ivec2(gl_FragCoord.xy);
    float depth = texelFetch(gbuffer_depth, texel, 0).r;
    // Reversed Z: depth 0 is the far plane at infinity, where nothing was drawn.
    if (depth <= 0.0) {
        out_color = vec4(frame.background.rgb, 1.0);
        return;
    }
    vec4 albedo_metallic = texelFetch(gbuffer_albedo, texel, 0);
    GBufferSurface s = unpack_gbuffer_normal(texelFetch(gbuffer_normal, texel, 0));
    int light_model = s.blinn_phong ? LIGHT_MODEL_BLINN_PHONG : LIGHT_MODEL_PBR;
    vec2 ndc = (gl_FragCoord.xy / vec2(textureSize(gbuffer_depth, 0))) * 2.0 - 1.0;
    vec4 world = pc.world_from_clip * vec4(ndc, depth, 1.0);
    vec3 world_pos = world.xyz / world.w;
#ifdef COAL_GBUFFER_EMISSION
    vec4 emission = texelFetch(gbuffer_emission, texel, 0);
#else
    vec4 emission = vec4(0.0, 0.0, 0.0, 1.0);
#endif
    vec3 color = shade_surface(albedo_metallic.rgb, albedo_metallic.a, s.roughness, light_model, s.n, world_pos,
                               s.receives_shadows, emission.a, gl_FragCoord.xy);
    out_color = vec4(min(color + emission.rgb, vec3(MAX_HDR)), 1.0);
}
