#version 450
// The UI pass's vertices: positions in points (top-left origin, y down like Vulkan's clip space),
// premultiplied sRGB colours, decoded to linear here so the sRGB window stores them exactly.

layout(location = 0) in vec2 in_position;
layout(location = 1) in vec2 in_uv;
layout(location = 2) in vec4 in_color;

layout(push_constant) uniform UiConstants {
    // The window's size in points.
    vec2 screen_points;
    // 1 when the window's format is sRGB-encoding (the usual case), 0 when the shader encodes.
    float srgb_target;
} ui;

layout(location = 0) out vec4 out_color;
layout(location = 1) out vec2 out_uv;

vec3 srgb_to_linear(vec3 c) {
    return mix(c / 12.92, pow((c + 0.055) / 1.055, vec3(2.4)), step(vec3(0.04045), c));
}

void main() {
    out_color = vec4(srgb_to_linear(in_color.rgb), in_color.a);
    out_uv = in_uv;
    vec2 ndc = 2.0 * in_position / max(ui.screen_points, vec2(1.0)) - 1.0;
    gl_Position = vec4(ndc, 0.0, 1.0);
}
