#version 450
#include "common.glsl"
#include "lighting.glsl"
#include "shadow.glsl"

layout(location = 0) in vec3 in_world_pos;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;

layout(location = 0) out vec4 out_color;

void main() {
    vec4 base = texture(base_color_map, in_uv) * material.base_color;
    vec3 n = safe_normalize(in_normal, vec3(0.0, 1.0, 0.0));
    // Light both sides of thin geometry: a back face seen by the camera uses the flipped normal.
    if (!gl_FrontFacing) {
        n = -n;
    }
    vec3 v = safe_normalize(frame.camera_pos.xyz - in_world_pos, n);
    vec3 color = vec3(0.0);
    uint count = min(frame.light_count.x, uint(MAX_LIGHTS));
    for (uint i = 0u; i < count; ++i) {
        vec3 l;
        vec3 radiance = incoming_light(frame.lights[i], in_world_pos, l);
        int shadow = int(frame.lights[i].cone.z);
        if (shadow >= 0 && draw.normal_col0.w > 0.5) {
            radiance *= shadow_visibility(shadow, in_world_pos, n, l);
        }
        color += blinn_phong(base.rgb, material.params.y, n, v, l, radiance);
    }
    color += hemisphere_ambient(base.rgb, n, frame.sky_ambient.rgb, frame.ground_ambient.rgb);
    out_color = vec4(color, base.a);
}
