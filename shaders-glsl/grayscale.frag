#version 450
#include "post.glsl"

layout(location = 0) in vec2 in_uv;
layout(location = 0) out vec4 out_color;

// Rec. 709 luminance of linear colour.
void main() {
    vec3 c = texture(input_a, in_uv).rgb;
    float y = dot(c, vec3(0.2126, 0.7152, 0.0722));
    out_color = vec4(vec3(y), 1.0);
}
