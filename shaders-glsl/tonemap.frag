#version 450
#include "color.glsl"
#include "post.glsl"

layout(location = 0) in vec2 in_uv;
layout(location = 0) out vec4 out_color;

void main() {
    vec3 hdr = texture(input_a, in_uv).rgb + texture(input_b, in_uv).rgb * post.params.z;
    out_color = vec4(tonemap(hdr * post.params.x, int(post.params.y + 0.5)), 1.0);
}
