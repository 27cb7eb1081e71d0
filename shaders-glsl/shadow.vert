#version 450
// Depth-only rendering into a shadow map: each instance's world position through the face's
// clip-from-world (the instance set is this pass's only set).
#define COAL_INSTANCE_SET 0
#include "instance.glsl"

layout(location = 0) in vec3 in_position;

layout(push_constant) uniform ShadowConstants {
    mat4 clip_from_world;
} face;

void main() {
    gl_Position = face.clip_from_world * (instance_records[current_draw()].model * vec4(in_position, 1.0));
}
