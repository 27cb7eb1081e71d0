// The froxel grid's depth slices, the same formulas as ClusterGrid in
// engine/src/plan/lights.rs: a point at depth z (along the camera's view) is in slice
// floor(scale * f(z) + bias), f = ln for a perspective camera and the identity for an
// orthographic one; depth = (scale, bias, orthographic, 0).
#ifndef COAL_CLUSTERS_GLSL
#define COAL_CLUSTERS_GLSL

uint cluster_slice(float z, vec4 depth, uint slices) {
    float f = depth.z != 0.0 ? z : log(max(z, 1e-30));
    float s = floor(depth.x * f + depth.y);
    // NaN fails every comparison: it lands in slice 0.
    return s >= 0.0 ? uint(min(s, float(slices - 1u))) : 0u;
}

// The depth where slice k begins.
float cluster_slice_depth(uint k, vec4 depth) {
    float f = (float(k) - depth.y) / depth.x;
    return depth.z != 0.0 ? f : exp(f);
}

#endif
