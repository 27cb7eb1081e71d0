#version 450
#include "common.glsl"
#include "lighting.glsl"
#include "packing.glsl"
#include "surface_inputs.glsl"

// rgb: base colour (sRGB-encoded by the attachment), a: metallic.
layout(location = 0) out vec4 out_albedo;
// See packing.glsl.
layout(location = 1) out vec4 out_normal;
#ifdef COAL_GBUFFER_EMISSION
// rgb: emitted radiance, a: ambient occlusion. Only in frames whose materials emit or occlude.
layout(location = 2) out vec4 out_emission;
#endif

void main() {
    Surface o = fragment_surface();
    out_albedo = vec4(o.base.rgb, o.metallic);
    out_normal = pack_gbuffer_normal(o.n, o.roughness, in_receives_shadows > 0.5, material_light_model() == 1);
#ifdef COAL_GBUFFER_EMISSION
    out_emission = vec4(o.emissive, o.occlusion);
#endif
}
