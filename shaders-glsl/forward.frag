#version 450
#include "common.glsl"
#include "shading.glsl"
#include "surface_inputs.glsl"

layout(location = 0) out vec4 out_color;

void main() {
    Surface o = fragment_surface();
    vec3 color = shade_surface(o.base.rgb, o.metallic, o.roughness, material_light_model(), o.n, in_world_pos,
                               in_receives_shadows > 0.5, o.occlusion, gl_FragCoord.xy);
    float alpha = material_alpha_mode() == ALPHA_BLEND ? o.base.a : 1.0;
    out_color = vec4(min(color + o.emissive, vec3(MAX_HDR)), alpha);
}
