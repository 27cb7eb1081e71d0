//! Where a dropped model goes: resting by its bounds on the surface under the cursor (not sunk
//! into it), or a fixed distance in front of the camera along the cursor's ray when nothing is
//! under it.

use super::EditorState;
use coal_engine::frame::{FrameScene, SceneAssets};
use coal_engine::math::Aabb;
use coal_engine::picking::{pick, PickHit};
use egui::{Pos2, Rect};
use glam::Vec3;

/// How far in front of the camera a model goes when the cursor is over nothing.
pub(crate) const IN_FRONT: f32 = 5.0;

/// The translation of a model with object-space `bounds` dropped at `pos` in the viewport at
/// `rect` (unrotated, unit scale); `None` when the cursor gives no ray.
pub(crate) fn drop_translation(
    state: &mut EditorState,
    rect: Rect,
    pos: Pos2,
    bounds: &Aabb,
) -> Option<Vec3> {
    let ray = super::viewport::screen_ray(state, rect, pos)?;
    let frame = state.frame_scene(rect.width() / rect.height().max(1.0));
    let hit = pick(&frame, &state.doc.scene.assets, &mut state.bvh, &ray);
    let placed = match hit {
        Some(hit) => {
            let normal =
                surface_normal(&frame, &state.doc.scene.assets, &hit, ray.direction()).unwrap_or(Vec3::Y);
            resting_on(hit.point, normal, bounds)
        }
        None => ray.at(IN_FRONT),
    };
    placed.is_finite().then_some(placed)
}

/// The translation that sets a model with object-space `bounds` on a surface through `point`
/// with unit `normal`: its origin over the point along the normal, its bounds touching the
/// surface from the normal's side.
pub(crate) fn resting_on(point: Vec3, normal: Vec3, bounds: &Aabb) -> Vec3 {
    if bounds.is_empty() || !bounds.min.is_finite() || !bounds.max.is_finite() || !normal.is_finite() {
        return point;
    }
    let lowest = bounds.corners().iter().map(|c| c.dot(normal)).fold(f32::INFINITY, f32::min);
    point - normal * lowest
}

/// The world-space normal of the triangle `hit` struck, turned to face the ray (`towards` is
/// its direction); `None` for a degenerate triangle.
fn surface_normal(frame: &FrameScene, assets: &SceneAssets, hit: &PickHit, towards: Vec3) -> Option<Vec3> {
    let draw = frame.draws.get(hit.draw_index)?;
    let mesh = assets.meshes.get(draw.mesh.0 as usize)?;
    let corner = |k: usize| -> Option<Vec3> {
        let index = *mesh.indices.get(3 * hit.triangle + k)? as usize;
        Some(draw.world.transform_point3(Vec3::from(mesh.vertices.get(index)?.position)))
    };
    let (a, b, c) = (corner(0)?, corner(1)?, corner(2)?);
    let n = (b - a).cross(c - a).try_normalize()?;
    Some(if n.dot(towards) > 0.0 { -n } else { n })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_model_rests_on_the_surface_by_its_bounds_whatever_the_surface_faces() {
        // A unit cube centred on its origin: half of it would sink into the floor.
        let cube = Aabb::new(Vec3::splat(-0.5), Vec3::splat(0.5));
        assert_eq!(resting_on(Vec3::new(2.0, 0.0, 1.0), Vec3::Y, &cube), Vec3::new(2.0, 0.5, 1.0));
        // A model standing on its origin already rests there.
        let statue = Aabb::new(Vec3::new(-0.2, 0.0, -0.2), Vec3::new(0.2, 2.0, 0.2));
        assert_eq!(resting_on(Vec3::ZERO, Vec3::Y, &statue), Vec3::ZERO);
        // On a wall facing +X, it stands off the wall by its half width.
        assert_eq!(resting_on(Vec3::new(3.0, 1.0, 0.0), Vec3::X, &cube), Vec3::new(3.5, 1.0, 0.0));
        assert_eq!(resting_on(Vec3::ONE, Vec3::Y, &Aabb::EMPTY), Vec3::ONE, "no bounds: at the point");
        assert_eq!(resting_on(Vec3::ONE, Vec3::NAN, &cube), Vec3::ONE);
    }
}
