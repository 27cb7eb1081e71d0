// Generates the DFG lookup table at start-up (vk-backend/src/dfg.rs): texel (i, j) holds
// dfg_integrate at N.V = i / (width - 1) and perceptual roughness j / (height - 1); read it
// through dfg_lut_uv.
#version 450
#extension GL_GOOGLE_include_directive : require

#include "dfg.glsl"

layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0, rgba16f) uniform writeonly image2D lut;
layout(push_constant) uniform Params {
    // x: samples per texel.
    uvec4 samples;
} params;

void main() {
    ivec2 size = imageSize(lut);
    ivec2 texel = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(texel, size))) {
        return;
    }
    vec2 at = vec2(texel) / vec2(max(size - 1, ivec2(1)));
    imageStore(lut, texel, vec4(dfg_integrate(at.x, at.y, params.samples.x), 0.0, 1.0));
}
