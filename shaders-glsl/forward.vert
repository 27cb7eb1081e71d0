#version 450
#include "common.glsl"
#include "instance.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;
layout(location = 3) in vec4 in_tangent;
layout(location = 4) in vec2 in_uv1;
layout(location = 5) in vec4 in_color;

layout(location = 0) out vec3 out_world_pos;
layout(location = 1) out vec3 out_normal;
layout(location = 2) out vec2 out_uv;
layout(location = 3) out vec3 out_tangent;
layout(location = 4) out vec3 out_bitangent;
layout(location = 5) out vec2 out_uv1;
layout(location = 6) out vec4 out_color;
layout(location = COAL_RECEIVES_SHADOWS_LOCATION) flat out float out_receives_shadows;

void main() {
    Instance draw = instance_records[current_draw()];
    vec4 world = draw.model * vec4(in_position, 1.0);
    mat3 normal_matrix = mat3(draw.normal_col0.xyz, draw.normal_col1.xyz, draw.normal_col2.xyz);
    out_world_pos = world.xyz;
    out_normal = normal_matrix * in_normal;
    out_uv = in_uv;
    out_uv1 = in_uv1;
    out_color = in_color;
    // Tangent and bitangent go through the model matrix itself (they lie in the surface), the
    // bitangent built in object space so a mirrored draw keeps the map's handedness.
    mat3 model3 = mat3(draw.model);
    out_tangent = model3 * in_tangent.xyz;
    out_bitangent = model3 * (cross(in_normal, in_tangent.xyz) * in_tangent.w);
    out_receives_shadows = draw.normal_col0.w;
    gl_Position = frame.view_proj * world;
}
