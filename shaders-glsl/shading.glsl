// The direct and ambient lighting of one surface point: the same code for the forward pass and
// the deferred lighting pass, so both paths give the same image.
#ifndef COAL_SHADING_GLSL
#define COAL_SHADING_GLSL

#include "frame.glsl"
#include "lighting.glsl"
#include "shadow.glsl"

vec3 shade_surface(vec3 albedo, float roughness, vec3 n, vec3 world_pos, bool receives_shadows) {
    vec3 v = safe_normalize(frame.camera_pos.xyz - world_pos, n);
    vec3 color = vec3(0.0);
    uint count = min(frame.light_count.x, uint(MAX_LIGHTS));
    for (uint i = 0u; i < count; ++i) {
        vec3 l;
        vec3 radiance = incoming_light(frame.lights[i], world_pos, l);
        int shadow = int(frame.lights[i].cone.z);
        if (shadow >= 0 && receives_shadows) {
            radiance *= shadow_visibility(shadow, world_pos, n, l);
        }
        color += blinn_phong(albedo, roughness, n, v, l, radiance);
    }
    return color + hemisphere_ambient(albedo, n, frame.sky_ambient.rgb, frame.ground_ambient.rgb);
}

#endif
