//! Extraction: one pass over the world that produces the immutable [`FrameScene`].
//!
//! Reads only [`WorldTransform`]s as the last propagation left them, so run
//! [`Scene::update`] (or [`Scene::propagate_transforms`]) first. Nothing non-finite leaves
//! here: entities flagged [`Degenerate`] or with an unusable matrix give no draw, light or
//! camera.

use super::components::{CameraComponent, Degenerate, Light, LightKind, Render, WorldTransform};
use super::propagate::world_matrix_is_usable;
use super::Scene;
use crate::camera::Camera;
use crate::frame::{DrawItem, FrameLight, FrameScene, SceneAssets};
use glam::{Mat3, Mat4, Vec3};
use hecs::World;
use rayon::prelude::*;

/// Entities per rayon task (see `propagate::BATCH`).
const BATCH: u32 = 4096;
/// Field of view of the camera that frames the scene when it has none.
const FALLBACK_FOV_Y: f32 = 0.8;
/// Direction of that camera: from the front, a little above.
const FALLBACK_VIEW_DIR: Vec3 = Vec3::new(0.0, -0.35, -1.0);

impl Scene {
    /// The frame as the renderer sees it. `aspect_hint` (width / height) only matters for the
    /// framing camera used when no [`CameraComponent`] is active: below 1 it backs off so the
    /// scene fits the narrower horizontal field of view too.
    pub fn extract(&self, aspect_hint: f32) -> FrameScene {
        extract_frame(&self.world, &self.assets, self, aspect_hint)
    }
}

/// [`Scene::extract`] on its parts; `scene` supplies the environment.
fn extract_frame(world: &World, assets: &SceneAssets, scene: &Scene, aspect_hint: f32) -> FrameScene {
    let draws = extract_draws(world, assets);
    let lights = extract_lights(world);
    let camera = extract_camera(world).unwrap_or_else(|| {
        let bounds = draws.iter().fold(crate::math::Aabb::EMPTY, |acc, d| acc.union(&d.world_aabb));
        framing_camera(&bounds, aspect_hint)
    });
    FrameScene {
        camera,
        lights,
        sky_ambient: scene.environment.sky_ambient,
        ground_ambient: scene.environment.ground_ambient,
        background: scene.environment.background,
        skybox: assets.skybox.is_some(),
        draws,
    }
}

/// Whether a draw at `m` can be shaded: usable, and with a normal matrix of rank 2 or more.
/// Two zero scale axes flatten the model to a line or a point, which covers no pixel and whose
/// cofactor is zero, so the renderer would normalise a zero normal.
fn drawable(m: &Mat4) -> bool {
    if !world_matrix_is_usable(m) {
        return false;
    }
    let m3 = Mat3::from_mat4(*m);
    let cofactor = [m3.y_axis.cross(m3.z_axis), m3.z_axis.cross(m3.x_axis), m3.x_axis.cross(m3.y_axis)];
    cofactor.iter().any(|c| *c != Vec3::ZERO)
}

fn extract_draws(world: &World, assets: &SceneAssets) -> Vec<DrawItem> {
    let mut query = world.query::<(&Render, &WorldTransform)>().without::<&Degenerate>();
    let batches: Vec<_> = query.iter_batched(BATCH).collect();
    batches
        .into_par_iter()
        .flat_map_iter(|batch| {
            batch
                .filter(|(_, (render, world))| render.visible && drawable(&world.0))
                .filter_map(|(entity, (render, world))| {
                    let model = assets.models.get(render.model.0 as usize)?;
                    Some(model.parts.iter().filter_map(move |&(mesh, material)| {
                        // A part whose mesh is missing cannot be drawn; skip it, not the model.
                        let mesh_aabb = assets.meshes.get(mesh.0 as usize)?.aabb;
                        let material = render.material_override.unwrap_or(material);
                        let asset = assets.materials.get(material.0 as usize);
                        let transparent = asset.is_some_and(|m| m.material.blends());
                        let alpha_masked = asset.is_some_and(|m| m.material.alpha_cutoff().is_some());
                        let emission_target = asset.is_some_and(|m| {
                            m.occlusion_texture.is_some() || m.material.emissive.iter().any(|&e| e > 0.0)
                        });
                        Some(DrawItem {
                            mesh,
                            material,
                            world: world.0,
                            world_aabb: mesh_aabb.transformed(&world.0),
                            casts_shadows: render.casts_shadows,
                            receives_shadows: render.receives_shadows,
                            transparent,
                            emission_target,
                            alpha_masked,
                            entity: Some(entity),
                        })
                    }))
                })
                .flatten()
        })
        .collect()
}

fn extract_lights(world: &World) -> Vec<FrameLight> {
    let mut query = world.query::<(&Light, &WorldTransform)>().without::<&Degenerate>();
    query.iter().filter_map(|(_, (light, world))| frame_light(light, &world.0)).collect()
}

/// A light placed by `world`, or `None` when anything about it is not finite.
pub fn frame_light(light: &Light, world: &Mat4) -> Option<FrameLight> {
    if !world_matrix_is_usable(world) {
        return None;
    }
    // A zero scale on the light's entity leaves no axis to aim by; point down, as
    // FrameLight::directional does for a zero vector.
    let direction = world.transform_vector3(Vec3::NEG_Z).normalize_or(Vec3::NEG_Y);
    let position = world.w_axis.truncate();
    let radiance = light.color * light.intensity;
    let (range, cos_inner, cos_outer) = match light.kind {
        LightKind::Directional => (f32::INFINITY, -1.0, -1.0),
        LightKind::Point => (light.range, -1.0, -1.0),
        LightKind::Spot => {
            let inner = light.inner_cone.clamp(0.0, std::f32::consts::PI);
            // The falloff runs from inner to outer; a smaller outer would divide by a
            // negative width in the shader.
            let outer = light.outer_cone.clamp(inner, std::f32::consts::PI);
            (light.range, inner.cos(), outer.cos())
        }
    };
    let finite = radiance.is_finite() && !range.is_nan() && cos_inner.is_finite() && cos_outer.is_finite();
    finite.then_some(FrameLight {
        kind: light.kind,
        position,
        direction,
        radiance,
        range,
        cos_inner,
        cos_outer,
        casts_shadows: light.casts_shadows,
        shadow: light.shadow,
    })
}

fn extract_camera(world: &World) -> Option<Camera> {
    let mut query = world.query::<(&CameraComponent, &WorldTransform)>().without::<&Degenerate>();
    query
        .iter()
        .find_map(|(_, (camera, world))| camera.active.then(|| frame_camera(camera, &world.0)).flatten())
}

/// The camera placed by `world`: eye at its translation, looking along its -Z, up its Y.
/// `None` when the transform gives no finite view direction.
pub fn frame_camera(camera: &CameraComponent, world: &Mat4) -> Option<Camera> {
    if !world.is_finite() {
        return None;
    }
    let eye = world.w_axis.truncate();
    let forward = world.transform_vector3(Vec3::NEG_Z).try_normalize()?;
    // Camera::view replaces an up parallel to the view, so a flattened Y axis is harmless.
    let up = world.transform_vector3(Vec3::Y).normalize_or(Vec3::Y);
    Some(Camera {
        eye,
        target: eye + forward,
        up,
        fov_y: camera.fov_y,
        near: camera.near,
        orthographic: false,
    })
}

/// The camera that frames `bounds` when the scene has none.
fn framing_camera(bounds: &crate::math::Aabb, aspect: f32) -> Camera {
    let aspect = if aspect.is_finite() && aspect > 0.0 { aspect } else { 1.0 };
    // Camera::framing fits the vertical field of view; on a portrait target the horizontal
    // one is narrower, so frame with that angle and keep the real vertical one.
    let fit_fov =
        if aspect < 1.0 { 2.0 * ((FALLBACK_FOV_Y * 0.5).tan() * aspect).atan() } else { FALLBACK_FOV_Y };
    let mut camera = Camera::framing(bounds, fit_fov, FALLBACK_VIEW_DIR);
    camera.fov_y = FALLBACK_FOV_Y;
    camera
}
