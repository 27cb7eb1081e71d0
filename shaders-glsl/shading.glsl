// The direct and ambient lighting of one surface point: the same code for the forward pass and
// the deferred lighting pass, so both paths give the same image.
#ifndef COAL_SHADING_GLSL
#define COAL_SHADING_GLSL

#include "frame.glsl"
#include "lighting.glsl"
#include "brdf.glsl"
#include "shadow.glsl"

#define LIGHT_MODEL_PBR 0
#define LIGHT_MODEL_BLINN_PHONG 1

// `light_model`: LIGHT_MODEL_PBR (Cook-Torrance GGX, see brdf.glsl) or LIGHT_MODEL_BLINN_PHONG.
vec3 shade_surface(vec3 albedo, float metallic, float roughness, int light_model, vec3 n, vec3 world_pos,
                   bool receives_shadows) {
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
        if (light_model == LIGHT_MODEL_BLINN_PHONG) {
            color += blinn_phong(albedo, roughness, n, v, l, radiance);
        } else {
            color += brdf_direct(albedo, metallic, roughness, n, v, l) * radiance;
        }
    }
    if (light_model == LIGHT_MODEL_BLINN_PHONG) {
        return color + hemisphere_ambient(albedo, n, frame.sky_ambient.rgb, frame.ground_ambient.rgb);
    }
    // Ambient for PBR: the diffuse part of the hemisphere light, which metals do not have, and
    // its specular reflection weighted by Fresnel at N.V (a stand-in until prefiltered
    // environment lighting exists).
    float m = clamp(metallic, 0.0, 1.0);
    vec3 f0 = mix(vec3(0.04), albedo, m);
    vec3 r = reflect(-v, n);
    vec3 diffuse = hemisphere_ambient(albedo * (1.0 - m), n, frame.sky_ambient.rgb, frame.ground_ambient.rgb);
    vec3 fresnel = f_schlick(f0, clamp(dot(n, v), 0.0, 1.0));
    vec3 specular = fresnel * mix(frame.ground_ambient.rgb, frame.sky_ambient.rgb, clamp(r.y * 0.5 + 0.5, 0.0, 1.0));
    return color + diffuse + specular;
}

#endif
