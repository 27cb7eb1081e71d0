#version 450
#include "frame.glsl"

layout(location = 0) in vec2 in_uv;
layout(location = 0) out vec4 out_color;

// The skybox (equirectangular, linear RGB; engine/src/skybox.rs) when frame.light_count.w is 1.
layout(set = 1, binding = 0) uniform sampler2D sky_map;
layout(set = 1, binding = 2) uniform sampler2D scene_depth;

layout(push_constant) uniform SkyConstants {
    // Inverse of the camera's clip-from-world: the view ray of each pixel.
    mat4 world_from_clip;
} pc;

// The sky drawn where nothing was rendered: the scene's skybox, or else a procedural one, a
// gradient from the background colour at the horizon to a brighter tint of the sky ambient at
// the zenith, and a glow around the first directional light.
void main() {
    if (texelFetch(scene_depth, ivec2(gl_FragCoord.xy), 0).r > 0.0) {
        discard;
    }
    vec2 ndc = (gl_FragCoord.xy / vec2(textureSize(scene_depth, 0))) * 2.0 - 1.0;
    // Reversed Z: depth 1 is the near plane, a finite point on this pixel's ray.
    vec4 near = pc.world_from_clip * vec4(ndc, 1.0, 1.0);
    vec3 dir = near.xyz / near.w - frame.camera_pos.xyz;
    float len2 = dot(dir, dir);
    dir = len2 > 1e-20 ? dir * inversesqrt(len2) : vec3(0.0, 1.0, 0.0);
    float up = clamp(dir.y, -1.0, 1.0);
    if (frame.light_count.w != 0u) {
        // u = 1/2 + atan2(x, -z) / 2 pi, v = acos(y) / pi; v stays half a texel inside the image
        // so the wrapping sampler wraps only around the horizon, never over a pole.
        vec2 size = vec2(textureSize(sky_map, 0));
        // atan(0, 0) is undefined: straight up or down reads the middle column.
        float u = abs(dir.x) + abs(dir.z) > 1e-12 ? 0.5 + atan(dir.x, -dir.z) * (0.5 / 3.14159265) : 0.5;
        float v = clamp(acos(up) / 3.14159265, 0.5 / size.y, 1.0 - 0.5 / size.y);
        out_color = vec4(textureLod(sky_map, vec2(u, v), 0.0).rgb, 1.0);
        return;
    }
    vec3 zenith = frame.sky_ambient.rgb * 3.0;
    vec3 color = mix(frame.background.rgb, zenith, smoothstep(-0.05, 0.7, up));
    color = mix(color, frame.ground_ambient.rgb, smoothstep(0.0, -0.3, up));
    // The first directional light is the sun (directional lights come first).
    if (frame.clusters.w > 0u && frame.light_count.x > 0u) {
        Light light = frame.head[0];
        float c = max(dot(dir, -light.direction_kind.xyz), 0.0);
        color += light.radiance.rgb * (0.02 * pow(c, 8.0) + 0.5 * pow(c, 2000.0));
    }
    out_color = vec4(color, 1.0);
}
