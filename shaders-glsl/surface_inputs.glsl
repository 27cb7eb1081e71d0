// The fragment inputs forward.vert writes, shared by forward.frag and gbuffer.frag.
#ifndef COAL_SURFACE_INPUTS_GLSL
#define COAL_SURFACE_INPUTS_GLSL

#include "common.glsl"
#include "alpha_test.glsl"

layout(location = 0) in vec3 in_world_pos;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;
layout(location = 3) in vec3 in_tangent;
layout(location = 4) in vec3 in_bitangent;
layout(location = 5) in vec2 in_uv1;
layout(location = 6) in vec4 in_color;
// 1 when the draw receives shadows (from its instance record, see forward.vert).
layout(location = COAL_RECEIVES_SHADOWS_LOCATION) flat in float in_receives_shadows;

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

// The material's light model, or the frame's override (see frame.glsl).
int material_light_model() {
    return frame.light_count.z == 0u ? int(material.params.z + 0.5) : int(frame.light_count.z) - 1;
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
