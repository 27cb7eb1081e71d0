#version 450
#include "post.glsl"

layout(location = 0) in vec2 in_uv;
layout(location = 0) out vec4 out_color;

// One direction of a separable Gaussian: params.xy the direction, params.z sigma in pixels.
// Taps are paired and placed between texels so bilinear filtering does two taps' work
// (Rakos 2010, "Efficient Gaussian blur with linear sampling").
void main() {
    vec2 dir = post.params.xy * post.texel.xy;
    float sigma = max(post.params.z, 1e-3);
    int radius = int(ceil(3.0 * sigma));
    float w0 = 1.0;
    vec3 sum = texture(input_a, in_uv).rgb;
    float total = w0;
    for (int i = 1; i <= radius; i += 2) {
        float wa = exp(-0.5 * float(i * i) / (sigma * sigma));
        float wb = exp(-0.5 * float((i + 1) * (i + 1)) / (sigma * sigma));
        float w = wa + wb;
        float offset = (float(i) * wa + float(i + 1) * wb) / max(w, 1e-20);
        sum += (texture(input_a, in_uv + dir * offset).rgb + texture(input_a, in_uv - dir * offset).rgb) * w;
        total += 2.0 * w;
    }
    out_color = vec4(sum / total, 1.0);
}
