#version 450
#include "post.glsl"

// The editor's ground grid on the y = 0 plane over the HDR image, behind whatever the depth
// buffer holds in front of it: 1 m lines, 10 m lines, the X axis red and the Z axis blue,
// fading with distance from post.params.xyz (the camera) over post.params.w, and where lines
// would be closer together than pixels (so it never shimmers into moire).
//
// input_a: the HDR image. input_b: the camera's depth (reversed Z: 1 near, 0 infinitely far).
// post.matrix: world-from-clip (the inverse of the camera's clip-from-world).

layout(location = 0) in vec2 in_uv;
layout(location = 0) out vec4 out_color;

// Coverage of lines every `spacing` metres at `p`, anti-aliased over one pixel.
float lines(vec2 p, float spacing) {
    vec2 c = p / spacing;
    vec2 width = max(fwidth(c), vec2(1e-6));
    vec2 d = abs(fract(c - 0.5) - 0.5) / width;
    float coverage = 1.0 - min(min(d.x, d.y), 1.0);
    // Cells under about two pixels wide fade out instead of aliasing.
    return coverage * (1.0 - smoothstep(0.25, 0.5, max(width.x, width.y)));
}

// Coverage of the line where p.x (or p.y) is 0, two pixels wide.
float axis(float p) {
    float width = max(fwidth(p), 1e-6);
    return 1.0 - min(abs(p) / width * 0.5, 1.0);
}

void main() {
    vec3 colour = texture(input_a, in_uv).rgb;
    out_color = vec4(colour, 1.0);
    // The pixel's ray as two homogeneous points, at clip depth 1 (the near plane) and 0.5; the
    // plane y = 0 is where the ray's y crosses zero, and depth along it is linear in s.
    vec2 ndc = in_uv * 2.0 - 1.0;
    vec4 a = post.matrix * vec4(ndc, 1.0, 1.0);
    vec4 b = post.matrix * vec4(ndc, 0.5, 1.0);
    float dy = b.y - a.y;
    if (abs(dy) < 1e-12) {
        return;
    }
    float s = -a.y / dy;
    float depth = 1.0 - 0.5 * s;
    vec4 h = a + s * (b - a);
    if (!(depth > 0.0 && depth <= 1.0) || h.w <= 0.0 || isinf(s) || isnan(s)) {
        return;
    }
    // Reversed Z: the scene is in front of the grid where its depth is larger. A floor in the
    // plane itself is not in front: the grid shows on it.
    if (texture(input_b, in_uv).r > depth * 1.001) {
        return;
    }
    vec3 p = h.xyz / h.w;
    float fade = 1.0 - smoothstep(0.0, 1.0, distance(p, post.params.xyz) / max(post.params.w, 1e-3));
    float minor = lines(p.xz, 1.0) * 0.35;
    float major = lines(p.xz, 10.0) * 0.7;
    vec4 line = vec4(vec3(0.32), max(minor, major));
    float x_axis = axis(p.z);
    float z_axis = axis(p.x);
    line = mix(line, vec4(0.8, 0.12, 0.1, 0.9), x_axis);
    line = mix(line, vec4(0.1, 0.25, 0.9, 0.9), z_axis * (1.0 - x_axis));
    float alpha = clamp(line.a * fade, 0.0, 1.0);
    out_color = vec4(mix(colour, line.rgb, alpha), 1.0);
}
