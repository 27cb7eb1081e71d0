#version 450
// Depth into a shadow map for alpha-masked materials: shadow.vert's position, plus what the
// alpha test reads (both UV sets and the vertex colour's alpha).
#define COAL_INSTANCE_SET 0
#include "instance.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 2) in vec2 in_uv;
layout(location = 4) in vec2 in_uv1;
layout(location = 5) in vec4 in_color;

layout(location = 0) out vec2 out_uv;
layout(location = 1) out vec2 out_uv1;
layout(location = 2) out vec4 out_color;

layout(push_constant) uniform ShadowConstants {
    mat4 clip_from_world;
} face;

void main() {
    out_uv = in_uv;
    out_uv1 = in_uv1;
    out_color = in_color;
    gl_Position = face.clip_from_world * (instance_records[current_draw()].model * vec4(in_position, 1.0));
}
