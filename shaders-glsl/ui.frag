#version 450
// The UI pass's fragments: vertex colour times the texture (both premultiplied, linear here),
// blended with ONE, ONE_MINUS_SRC_ALPHA.

layout(location = 0) in vec4 in_color;
layout(location = 1) in vec2 in_uv;

layout(set = 0, binding = 0) uniform sampler2D ui_texture;

layout(push_constant) uniform UiConstants {
    vec2 screen_points;
    float srgb_target;
} ui;

layout(location = 0) out vec4 out_color;

vec3 linear_to_srgb(vec3 c) {
    return mix(c * 12.92, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, step(vec3(0.0031308), c));
}

void main() {
    vec4 color = in_color * texture(ui_texture, in_uv);
    out_color = ui.srgb_target > 0.5 ? color : vec4(linear_to_srgb(color.rgb), color.a);
}
