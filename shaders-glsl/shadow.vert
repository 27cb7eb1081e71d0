#version 450
// Depth-only rendering into a shadow map: position through the light's clip-from-object.

layout(location = 0) in vec3 in_position;

layout(push_constant) uniform ShadowConstants {
    mat4 clip_from_object;
} draw;

void main() {
    gl_Position = draw.clip_from_object * vec4(in_position, 1.0);
}
