//! The frame's uniform block: camera, environment, light counts, the froxel grid and how many
//! shadow views the views buffer holds.

use super::lights::LightLayout;
use crate::passes::frame_set::FrameUniforms;
use coal_engine::frame::FrameScene;
use coal_engine::material::LightModel;
use coal_engine::plan::{FramePlan, LightLoop, MAX_SHADOW_VIEWS};

/// The uniforms of `frame` as planned, for an output of `size`; `skybox` says whether the
/// scene's sky texture is bound.
pub(super) fn frame_uniforms(
    frame: &FrameScene,
    plan: &FramePlan,
    size: (u32, u32),
    skybox: bool,
    layout: LightLayout,
) -> FrameUniforms {
    let aspect = size.0 as f32 / size.1.max(1) as f32;
    let lights = &plan.lights;
    let (clusters, cluster_depth) = match &lights.shading {
        LightLoop::Clustered(grid) => {
            let [x, y, z] = grid.dims;
            ([x, y, z, layout.directional as u32], grid.depth_params())
        }
        _ => ([1, 1, 1, layout.directional as u32], [1.0, 0.0, 0.0, 0.0]),
    };
    FrameUniforms {
        view_proj: frame.camera.view_projection(aspect).to_cols_array_2d(),
        camera_pos: frame.camera.eye.extend(1.0).into(),
        camera_forward: frame.camera.forward().extend(0.0).into(),
        sky_ambient: frame.sky_ambient.extend(1.0).into(),
        ground_ambient: frame.ground_ambient.extend(1.0).into(),
        background: frame.background.extend(1.0).into(),
        light_count: [
            lights.order.len() as u32,
            plan.settings.energy_compensation as u32,
            match plan.settings.light_model {
                None => 0,
                Some(LightModel::Pbr) => 1,
                Some(LightModel::BlinnPhong) => 2,
            },
            skybox as u32,
        ],
        clusters,
        cluster_depth,
        viewport: [size.0 as f32, size.1 as f32, 0.0, 0.0],
        shadows: [
            plan.shadow_views.len().min(MAX_SHADOW_VIEWS) as u32,
            layout.sun_shadow as u32,
            layout.local_shadowed as u32,
            0,
        ],
        head: layout.head,
    }
}
