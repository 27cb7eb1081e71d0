#version 450
#include "post.glsl"

layout(location = 0) in vec2 in_uv;
layout(location = 0) out vec4 out_color;

// 13-tap downsample of Jimenez 2014: five overlapping 2x2 boxes, weighted.
void main() {
    vec2 t = post.texel.xy;
    vec3 a = texture(input_a, in_uv + t * vec2(-2, -2)).rgb;
    vec3 b = texture(input_a, in_uv + t * vec2(0, -2)).rgb;
    vec3 c = texture(input_a, in_uv + t * vec2(2, -2)).rgb;
    vec3 d = texture(input_a, in_uv + t * vec2(-2, 0)).rgb;
    vec3 e = texture(input_a, in_uv).rgb;
    vec3 f = texture(input_a, in_uv + t * vec2(2, 0)).rgb;
    vec3 g = texture(input_a, in_uv + t * vec2(-2, 2)).rgb;
    vec3 h = texture(input_a, in_uv + t * vec2(0, 2)).rgb;
    vec3 i = texture(input_a, in_uv + t * vec2(2, 2)).rgb;
    vec3 j = texture(input_a, in_uv + t * vec2(-1, -1)).rgb;
    vec3 k = texture(input_a, in_uv + t * vec2(1, -1)).rgb;
    vec3 l = texture(input_a, in_uv + t * vec2(-1, 1)).rgb;
    vec3 m = texture(input_a, in_uv + t * vec2(1, 1)).rgb;
    vec3 sum = e * 0.125 + (a + c + g + i) * 0.03125 + (b + d + f + h) * 0.0625 + (j + k + l + m) * 0.125;
    out_color = vec4(sum, 1.0);
}
