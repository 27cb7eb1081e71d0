// The alpha test of alpha-masked materials (fragment shaders only: it reads the mip level),
// shared by the lit passes and the masked shadow pass.
#ifndef COAL_ALPHA_TEST_GLSL
#define COAL_ALPHA_TEST_GLSL

#include "material.glsl"

// Whether an alpha-masked fragment of alpha `a` is cut away. The alpha is scaled up by the mip
// level the texture is read at (Golus's mip-aware cutoff): box-filtered mips average a thin
// opaque shape with its clear surroundings, so without it foliage and fences thin out and
// vanish in the distance. Alpha-to-coverage would do better but needs MSAA, which Coal has not.
bool material_cut(float a, SurfaceInputs s) {
    if (material_alpha_mode() != ALPHA_MASK) {
        return false;
    }
    if (material_has(SLOT_BASE_COLOR)) {
        float level = textureQueryLod(base_color_map, material_uv(SLOT_BASE_COLOR, s.uv0, s.uv1)).x;
        a *= 1.0 + max(level, 0.0) * 0.25;
    }
    return a < material.alpha.y;
}

#endif
