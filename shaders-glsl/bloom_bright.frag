#version 450
#include "post.glsl"

layout(location = 0) in vec2 in_uv;
layout(location = 0) out vec4 out_color;

// Keeps what is brighter than the threshold, with a soft knee so the cut does not band; the
// 4-tap box average halves the resolution without aliasing (Jimenez 2014, "Next generation post
// processing in Call of Duty: Advanced Warfare").
void main() {
    vec2 t = post.texel.xy;
    vec3 c = 0.25 * (texture(input_a, in_uv + vec2(-t.x, -t.y)).rgb + texture(input_a, in_uv + vec2(t.x, -t.y)).rgb
                   + texture(input_a, in_uv + vec2(-t.x, t.y)).rgb + texture(input_a, in_uv + vec2(t.x, t.y)).rgb);
    c = mix(c, vec3(0.0), isnan(c));
    c = min(c, vec3(65504.0));
    float brightness = max(c.r, max(c.g, c.b));
    float threshold = post.params.x;
    float knee = threshold * 0.5;
    float soft = clamp(brightness - threshold + knee, 0.0, 2.0 * knee);
    soft = soft * soft / (4.0 * knee + 1e-5);
    float contribution = max(soft, brightness - threshold) / max(brightness, 1e-5);
    out_color = vec4(c * contribution, 1.0);
}
