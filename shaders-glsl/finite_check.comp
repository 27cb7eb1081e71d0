// Counts the NaN and infinite texels of one colour image into counters[index]
// (`coal render --check-finite`; vk-backend/src/passes/finite.rs).
#version 450

layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0) uniform sampler2D image;
layout(set = 0, binding = 1, std430) buffer Counters {
    uint counters[];
};
layout(push_constant) uniform Params {
    // x: the counter this image adds to.
    uvec4 index;
} params;

void main() {
    ivec2 size = textureSize(image, 0);
    ivec2 texel = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(texel, size))) {
        return;
    }
    vec4 c = texelFetch(image, texel, 0);
    if (any(isnan(c)) || any(isinf(c))) {
        atomicAdd(counters[params.index.x], 1u);
    }
}
