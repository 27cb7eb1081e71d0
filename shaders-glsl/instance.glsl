// The instance set of the passes that draw meshes (vertex shaders only): every draw's transforms,
// and the draws each instanced draw call draws. Must match vk-backend/src/instances.rs.
//
// A draw call's instances are a range of instance_draws, starting at its firstInstance; in
// Vulkan gl_InstanceIndex already counts from firstInstance, so instance_draws[gl_InstanceIndex]
// is this instance's draw, and instance_records[that] its transforms.
#ifndef COAL_INSTANCE_GLSL
#define COAL_INSTANCE_GLSL

// The set the instance set is bound at: 2 in the lit passes (after the frame and material sets),
// 0 in the shadow pass, which has no other set.
#ifndef COAL_INSTANCE_SET
#define COAL_INSTANCE_SET 2
#endif

struct Instance {
    mat4 model;
    // Columns of the cofactor of the model's upper 3x3: correct for non-uniform, zero and
    // negative scale, unlike the inverse transpose, which does not exist for zero scale.
    // normal_col0.w: 1 when the draw receives shadows.
    vec4 normal_col0;
    vec4 normal_col1;
    vec4 normal_col2;
};

layout(std430, set = COAL_INSTANCE_SET, binding = 0) readonly buffer InstanceRecords {
    Instance instance_records[];
};

layout(std430, set = COAL_INSTANCE_SET, binding = 1) readonly buffer InstanceDraws {
    uint instance_draws[];
};

// The index in the frame's draws of the instance this vertex belongs to.
uint current_draw() {
    return instance_draws[gl_InstanceIndex];
}

#endif
