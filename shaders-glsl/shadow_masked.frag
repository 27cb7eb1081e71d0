#version 450
// The alpha test of a masked material in a shadow map: a fence casts a fenced shadow. Set 1 is
// the material (material.glsl), as in the lit passes; depth is written by the fixed function.
#include "alpha_test.glsl"

layout(location = 0) in vec2 in_uv;
layout(location = 1) in vec2 in_uv1;
layout(location = 2) in vec4 in_color;

void main() {
    SurfaceInputs s;
    s.normal = vec3(0.0, 1.0, 0.0);
    s.tangent = vec3(0.0);
    s.bitangent = vec3(0.0);
    s.uv0 = in_uv;
    s.uv1 = in_uv1;
    s.color = in_color;
    if (material_cut(material_base_color(s).a, s)) {
        discard;
    }
}
