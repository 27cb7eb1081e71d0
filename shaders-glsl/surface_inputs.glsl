// The fragment inputs forward.vert writes, shared by forward.frag and gbuffer.frag.
#ifndef COAL_SURFACE_INPUTS_GLSL
#define COAL_SURFACE_INPUTS_GLSL

#include "material.glsl"

layout(location = 0) in vec3 in_world_pos;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;
layout(location = 3) in vec3 in_tangent;
layout(location = 4) in vec3 in_bitangent;
layout(location = 5) in vec2 in_uv1;
layout(location = 6) in vec4 in_color;

SurfaceInputs surface_inputs() {
    SurfaceInputs s;
    s.normal = in_normal;
    s.tangent = in_tangent;
    s.bitangent = in_bitangent;
    s.uv0 = in_uv;
    s.uv1 = in_uv1;
    s.color = in_color;
    return s;
}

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

// The material at this fragment, lit from the side the camera sees: a back face (thin or
// double-sided geometry) uses the flipped normal. Masked fragments below the cutoff are gone
// (in the COAL_ALPHA_MASK variant, which passes drawing a masked material use).
Surface fragment_surface() {
    SurfaceInputs s = surface_inputs();
    vec4 base = material_base_color(s);
#ifdef COAL_ALPHA_MASK
    if (material_cut(base.a, s)) {
        discard;
    }
#endif
    Surface o = material_surface(s, base);
    if (!gl_FrontFacing) {
        o.n = -o.n;
    }
    return o;
}

#endif
