//! Hand-built frames for tests that run a graph of their own through the renderer.

use coal_engine::display_list::DisplayList;
use coal_engine::frame::FrameScene;
use coal_engine::graph::{CompiledGraph, ResourceId};
use coal_engine::math::Aabb;
use coal_engine::plan::FramePlan;
use coal_engine::settings::RenderSettings;
use coal_engine::{glam::Vec3, Camera};

/// A frame with nothing in it (the passes' uniforms need a camera).
pub fn empty_scene() -> FrameScene {
    let bounds = Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0));
    FrameScene {
        camera: Camera::framing(&bounds, 45f32.to_radians(), Vec3::NEG_Z),
        lights: Vec::new(),
        sky_ambient: Vec3::ZERO,
        ground_ambient: Vec3::ZERO,
        background: Vec3::ZERO,
        skybox: false,
        draws: Vec::new(),
    }
}

/// `graph` as a frame plan with an empty display list per pass (and the finite checks' counters
/// and images, if it has them).
pub fn plan_of(
    graph: CompiledGraph,
    settings: &RenderSettings,
    finite_checks: Option<(ResourceId, Vec<ResourceId>)>,
) -> FramePlan {
    let lists =
        graph.passes.iter().map(|p| DisplayList { pass: p.name.clone(), ..DisplayList::default() }).collect();
    FramePlan {
        graph,
        lists,
        shadow_views: Vec::new(),
        shadow_maps: Default::default(),
        settings: settings.clone(),
        finite_checks,
        ui: None,
        uploads: Default::default(),
        camera: (coal_engine::glam::Mat4::IDENTITY, coal_engine::glam::Vec3::ZERO),
        lights: Default::default(),
        clusters: None,
    }
}
