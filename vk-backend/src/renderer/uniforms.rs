//! The frame's uniform block: camera, environment, lights (each with the index of its shadow
//! map) and the shadow views' matrices and parameters.

use crate::passes::forward::{FrameUniforms, GpuLight, MAX_LIGHTS};
use coal_engine::frame::FrameScene;
use coal_engine::material::LightModel;
use coal_engine::plan::{FramePlan, CUBE_FACES, MAX_SHADOW_MAPS};

/// The uniforms of `frame` as planned, for an output of `aspect`; `skybox` says whether the
/// scene's sky texture is bound.
pub(super) fn frame_uniforms(
    frame: &FrameScene,
    plan: &FramePlan,
    aspect: f32,
    skybox: bool,
) -> FrameUniforms {
    let (lights, light_count, uniform_index) = pack_lights(frame, plan);
    let mut shadow_matrices = [[[0.0; 4]; 4]; MAX_SHADOW_MAPS * CUBE_FACES];
    let mut shadow_params = [[0.0; 4]; MAX_SHADOW_MAPS];
    let mut shadow_extra = [[1.0, 0.0, 0.0, 1.0]; MAX_SHADOW_MAPS];
    let mut shadow_lights = [0u32; MAX_SHADOW_MAPS];
    for (k, view) in plan.shadow_views.iter().enumerate().take(MAX_SHADOW_MAPS) {
        for (f, face) in view.faces.iter().enumerate().take(CUBE_FACES) {
            shadow_matrices[k * CUBE_FACES + f] = face.clip_from_world.to_cols_array_2d();
        }
        shadow_params[k] = view.params.to_array();
        shadow_extra[k] = view.extra.to_array();
        // A light that was left out shades nothing; its map is never read.
        shadow_lights[k] = uniform_index.get(view.light).copied().flatten().unwrap_or(u32::MAX);
    }
    FrameUniforms {
        view_proj: frame.camera.view_projection(aspect).to_cols_array_2d(),
        camera_pos: frame.camera.eye.extend(1.0).into(),
        sky_ambient: frame.sky_ambient.extend(1.0).into(),
        ground_ambient: frame.ground_ambient.extend(1.0).into(),
        background: frame.background.extend(1.0).into(),
        light_count: [
            light_count,
            plan.settings.energy_compensation as u32,
            match plan.settings.light_model {
                None => 0,
                Some(LightModel::Pbr) => 1,
                Some(LightModel::BlinnPhong) => 2,
            },
            skybox as u32,
        ],
        lights,
        shadow_matrices,
        shadow_params,
        shadow_extra,
        shadow_lights,
    }
}

/// The frame's lights as the shaders see them (lights with non-finite values are left out, and
/// those past [`MAX_LIGHTS`], with a warning), their count, and where each frame light went.
fn pack_lights(frame: &FrameScene, plan: &FramePlan) -> ([GpuLight; MAX_LIGHTS], u32, Vec<Option<u32>>) {
    let mut lights = [GpuLight::default(); MAX_LIGHTS];
    let mut count = 0;
    let mut uniform_index = vec![None; frame.lights.len()];
    for (i, light) in frame.lights.iter().enumerate() {
        if !(light.radiance.is_finite() && light.direction.is_finite() && light.position.is_finite()) {
            continue;
        }
        if count == MAX_LIGHTS {
            tracing::warn!("{} lights in the scene; frames shade the first {MAX_LIGHTS}", frame.lights.len());
            break;
        }
        let shadow = plan.shadow_views.iter().position(|v| v.light == i);
        lights[count] = GpuLight::new(light, shadow);
        uniform_index[i] = Some(count as u32);
        count += 1;
    }
    (lights, count as u32, uniform_index)
}
