#version 450
#include "common.glsl"
#include "lighting.glsl"
#include "packing.glsl"

layout(location = 0) in vec3 in_world_pos;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;
layout(location = 3) in vec3 in_tangent;
layout(location = 4) in vec3 in_bitangent;
layout(location = COAL_RECEIVES_SHADOWS_LOCATION) flat in float in_receives_shadows;

// rgb: base colour (sRGB-encoded by the attachment), a: metallic.
layout(location = 0) out vec4 out_albedo;
// See packing.glsl.
layout(location = 1) out vec4 out_normal;

void main() {
    vec4 base = texture(base_color_map, in_uv) * material.base_color;
    vec3 n = material_normal(in_normal, in_tangent, in_bitangent, in_uv);
    if (!gl_FrontFacing) {
        n = -n;
    }
    out_albedo = vec4(base.rgb, clamp(material.params.x, 0.0, 1.0));
    out_normal = pack_gbuffer_normal(n, material.params.y, in_receives_shadows > 0.5, material_light_model() == 1);
}
