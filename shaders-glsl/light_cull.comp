#version 450
// Light culling: lists, for every cluster of the froxel grid (engine/src/plan/lights.rs,
// ClusterGrid), the point and spot lights whose bounding sphere touches it.
//
// One workgroup per screen tile. First its invocations test every light against the tile's
// four side planes and the grid's depth range, into a bit mask of the tile's lights; then
// invocation k tests the mask's lights against the box around slice k of the tile and writes
// the slice's list. Lists hold light indices in ascending order (the mask is read bit by bit),
// so a pixel sums its lights in the same order as the loop over every light does.
#include "clusters.glsl"

#define MAX_LIGHTS 4096
#define GROUP 64u

layout(local_size_x = 64) in;

layout(push_constant) uniform Cull {
    // x, y: tiles across and down, z: depth slices (at most GROUP), w: spheres.
    uvec4 dims;
    // x: capacity of the index list, y: the first point or spot light's index among the
    // frame's lights (the directional ones come first), z: how many of the spheres (the first)
    // belong to lights with a shadow view.
    uvec4 limits;
    // The depth slicing (see cluster_slice).
    vec4 depth;
    // x, y: the view's half width and height per unit of depth (or in world units when z is 1:
    // orthographic).
    vec4 view;
} cull;

// Each point and spot light's bounding sphere in cluster space: xyz centre, w radius. A texel
// buffer: CPU devices gather it in one vector load (vk-backend/src/resources/texel_buffer.rs).
layout(set = 0, binding = 0) uniform samplerBuffer spheres;

vec4 sphere(uint i) {
    return texelFetch(spheres, int(i));
}
layout(std430, set = 0, binding = 1) buffer Grid {
    // x: index-list entries taken so far (zeroed before the pass).
    uvec4 header;
    // Offset and count of each cluster's lights in `indices`, and how many of them have a
    // shadow view.
    uvec4 cells[];
} grid;
layout(std430, set = 0, binding = 2) writeonly buffer Indices {
    uint indices[];
};

shared uint tile_mask[MAX_LIGHTS / 32];

// Whether sphere s is entirely outside the plane through the eye holding the tile's edge where
// x = slope * z (perspective), `inside` = 1 when the tile lies at greater x, -1 at smaller.
bool outside_edge(float x, float z, float radius, float slope, float inside) {
    return inside * (x - slope * z) * inversesqrt(1.0 + slope * slope) < -radius;
}

bool touches_box(vec4 s, vec3 lo, vec3 hi) {
    vec3 d = max(max(lo - s.xyz, s.xyz - hi), vec3(0.0));
    return dot(d, d) <= s.w * s.w;
}

void main() {
    uvec2 tile = gl_WorkGroupID.xy;
    uint t = gl_LocalInvocationIndex;
    uint count = min(cull.dims.w, uint(MAX_LIGHTS));
    uint words = (count + 31u) / 32u;
    for (uint w = t; w < words; w += GROUP) {
        tile_mask[w] = 0u;
    }
    barrier();
    bool ortho = cull.view.z != 0.0;
    vec2 lo = (2.0 * vec2(tile) / vec2(cull.dims.xy) - 1.0) * cull.view.xy;
    vec2 hi = (2.0 * vec2(tile + 1u) / vec2(cull.dims.xy) - 1.0) * cull.view.xy;
    float z_near = cluster_slice_depth(0u, cull.depth);
    float z_far = cluster_slice_depth(cull.dims.z, cull.depth);
    for (uint i = t; i < count; i += GROUP) {
        vec4 s = sphere(i);
        bool outside = s.z + s.w < z_near || s.z - s.w > z_far;
        if (ortho) {
            outside = outside || any(lessThan(s.xy + s.w, lo)) || any(greaterThan(s.xy - s.w, hi));
        } else {
            outside = outside || outside_edge(s.x, s.z, s.w, lo.x, 1.0) || outside_edge(s.x, s.z, s.w, hi.x, -1.0)
                || outside_edge(s.y, s.z, s.w, lo.y, 1.0) || outside_edge(s.y, s.z, s.w, hi.y, -1.0);
        }
        if (!outside) {
            atomicOr(tile_mask[i >> 5], 1u << (i & 31u));
        }
    }
    barrier();
    uint slice = t;
    if (slice >= cull.dims.z) {
        return;
    }
    float z0 = cluster_slice_depth(slice, cull.depth);
    float z1 = cluster_slice_depth(slice + 1u, cull.depth);
    vec3 box_lo = vec3(ortho ? lo : min(lo * z0, lo * z1), z0);
    vec3 box_hi = vec3(ortho ? hi : max(hi * z0, hi * z1), z1);
    // A pixel's depth and tile come from its own arithmetic (clusters.glsl): a margin keeps a
    // light that reaches just across a boundary in the lists on both sides.
    vec3 margin = vec3(1e-4 * max(max(abs(z0), abs(z1)), 1e-3));
    box_lo -= margin;
    box_hi += margin;
    uint hits = 0u;
    for (uint w = 0u; w < words; ++w) {
        uint bits = tile_mask[w];
        while (bits != 0u) {
            uint i = w * 32u + uint(findLSB(bits));
            bits &= bits - 1u;
            hits += touches_box(sphere(i), box_lo, box_hi) ? 1u : 0u;
        }
    }
    uint offset = atomicAdd(grid.header.x, hits);
    // Past the capacity a cluster keeps what fits (never more than the buffer holds).
    uint stored = offset < cull.limits.x ? min(hits, cull.limits.x - offset) : 0u;
    uint n = 0u;
    uint shadowed = 0u;
    for (uint w = 0u; w < words && n < stored; ++w) {
        uint bits = tile_mask[w];
        while (bits != 0u && n < stored) {
            uint i = w * 32u + uint(findLSB(bits));
            bits &= bits - 1u;
            if (touches_box(sphere(i), box_lo, box_hi)) {
                indices[offset + n] = cull.limits.y + i;
                n += 1u;
                // Ascending: the lights with a shadow view are the list's first ones.
                shadowed += i < cull.limits.z ? 1u : 0u;
            }
        }
    }
    grid.cells[(slice * cull.dims.y + tile.y) * cull.dims.x + tile.x] = uvec4(offset, stored, shadowed, 0u);
}
