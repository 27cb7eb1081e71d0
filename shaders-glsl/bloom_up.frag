#version 450
#include "post.glsl"

layout(location = 0) in vec2 in_uv;
layout(location = 0) out vec4 out_color;

// 3x3 tent upsample of the smaller level (input_a) added to this level's downsample (input_b).
void main() {
    vec2 t = post.texel.xy;
    vec3 sum = texture(input_a, in_uv).rgb * 4.0;
    sum += (texture(input_a, in_uv + t * vec2(-1, 0)).rgb + texture(input_a, in_uv + t * vec2(1, 0)).rgb
          + texture(input_a, in_uv + t * vec2(0, -1)).rgb + texture(input_a, in_uv + t * vec2(0, 1)).rgb) * 2.0;
    sum += texture(input_a, in_uv + t * vec2(-1, -1)).rgb + texture(input_a, in_uv + t * vec2(1, -1)).rgb
         + texture(input_a, in_uv + t * vec2(-1, 1)).rgb + texture(input_a, in_uv + t * vec2(1, 1)).rgb;
    out_color = vec4(sum / 16.0 + texture(input_b, in_uv).rgb, 1.0);
}
