//! Picking: which drawn surface lies under a pixel.
//!
//! A [`Ray`] from [`Ray::from_screen`] is tested against every draw's world bounds with a
//! robust slab test ([`ray_aabb`]), nearest box first, then exactly against the mesh's
//! triangles in object space through a per-mesh [`MeshBvh`] held in a [`BvhCache`].
//! Every step is finite by construction: bad input gives no ray or no hit, never NaN.
//! Alpha-masked surfaces are picked only where the renderer draws them ([`alpha`]).

mod alpha;
mod bvh;
mod ray;
mod slab;
mod triangle;

#[cfg(test)]
mod tests;

pub use bvh::{BvhCache, MeshBvh, TriangleHit};
pub use ray::Ray;
pub use slab::{gamma, ray_aabb};

use crate::frame::{FrameScene, SceneAssets};
use glam::{Mat4, Vec3, Vec4};

/// The nearest surface a pick ray hits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PickHit {
    /// The entity of the draw hit, if it has one.
    pub entity: Option<hecs::Entity>,
    /// Index of the draw in [`FrameScene::draws`].
    pub draw_index: usize,
    /// World-space distance along the (unit-direction) ray.
    pub t: f32,
    /// World-space hit point.
    pub point: Vec3,
    /// Triangle number in the draw's mesh.
    pub triangle: usize,
}

/// The nearest triangle of any draw in `frame` that `ray` hits.
///
/// Draws whose world matrix is non-finite, singular or not affine are skipped, as are draws
/// naming a mesh `assets` doesn't have.
pub fn pick(frame: &FrameScene, assets: &SceneAssets, cache: &mut BvhCache, ray: &Ray) -> Option<PickHit> {
    let mut candidates: Vec<(f32, usize)> = frame
        .draws
        .iter()
        .enumerate()
        .filter_map(|(i, draw)| ray_aabb(ray, &draw.world_aabb, f32::INFINITY).map(|(entry, _)| (entry, i)))
        .collect();
    candidates.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut best: Option<PickHit> = None;
    for (entry, draw_index) in candidates {
        let t_best = best.map_or(f32::INFINITY, |hit| hit.t);
        // Boxes are sorted by entry, so no later draw can hold a nearer surface.
        if entry > t_best {
            break;
        }
        let draw = &frame.draws[draw_index];
        let Some(mesh) = assets.meshes.get(draw.mesh.0 as usize) else { continue };
        let Some(object_from_world) = affine_inverse(&draw.world) else { continue };
        // The direction is transformed without renormalising, so a parameter `t` names the
        // same point on both rays: the object-space hit's `t` is the world distance as is,
        // whatever the scale.
        let Some(object_ray) = Ray::with_direction(
            object_from_world.transform_point3(ray.origin()),
            object_from_world.transform_vector3(ray.direction()),
        ) else {
            continue;
        };
        let bvh = cache.get_or_build(draw.mesh, mesh);
        let material = assets.materials.get(draw.material.0 as usize);
        let hit = match material.and_then(|m| Some((m, m.material.alpha_cutoff()?))) {
            Some((m, cutoff)) => {
                let solid = |hit: &TriangleHit| alpha::alpha_at(assets, m, mesh, hit) >= cutoff;
                bvh.intersect_where(mesh, &object_ray, t_best, &solid)
            }
            None => bvh.intersect(mesh, &object_ray, t_best),
        };
        if let Some(hit) = hit {
            best = Some(PickHit {
                entity: draw.entity,
                draw_index,
                t: hit.t,
                point: ray.at(hit.t),
                triangle: hit.triangle,
            });
        }
    }
    best
}

/// The inverse of an affine, finite, invertible matrix; `None` otherwise.
fn affine_inverse(m: &Mat4) -> Option<Mat4> {
    if !m.is_finite() || m.row(3) != Vec4::W || m.determinant() == 0.0 {
        return None;
    }
    let inverse = m.inverse();
    inverse.is_finite().then_some(inverse)
}
