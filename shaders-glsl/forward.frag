#version 450
#include "common.glsl"
#include "shading.glsl"

layout(location = 0) in vec3 in_world_pos;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;
layout(location = 3) in vec3 in_tangent;
layout(location = 4) in vec3 in_bitangent;
layout(location = COAL_RECEIVES_SHADOWS_LOCATION) flat in float in_receives_shadows;

layout(location = 0) out vec4 out_color;

void main() {
    vec4 base = texture(base_color_map, in_uv) * material.base_color;
    vec3 n = material_normal(in_normal, in_tangent, in_bitangent, in_uv);
    // Light both sides of thin geometry: a back face seen by the camera uses the flipped normal.
    if (!gl_FrontFacing) {
        n = -n;
    }
    vec3 color = shade_surface(base.rgb, material.params.x, material.params.y, material_light_model(), n,
                               in_world_pos, in_receives_shadows > 0.5);
    out_color = vec4(color, base.a);
}
