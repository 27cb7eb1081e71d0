//! View frusta as planes, for culling world-space AABBs before they enter a display list.

use crate::math::Aabb;
use glam::{Mat4, Vec3, Vec4};

/// Up to six inward-facing planes `(n, d)`: a point p is inside when `n . p + d >= 0` for all.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frustum {
    planes: [Vec4; 6],
    count: usize,
}

impl Frustum {
    /// The frustum of a clip-from-world matrix with Vulkan's 0..1 depth (Gribb & Hartmann 2001).
    ///
    /// With reversed Z the near plane is depth 1 (`w - z >= 0`) and the far plane depth 0
    /// (`z >= 0`); an infinite far plane degenerates to a zero normal and is left out, since
    /// nothing lies beyond infinity.
    pub fn from_clip(clip_from_world: &Mat4) -> Frustum {
        let m = clip_from_world.transpose();
        let (r0, r1, r2, r3) = (m.x_axis, m.y_axis, m.z_axis, m.w_axis);
        let candidates = [r3 + r0, r3 - r0, r3 + r1, r3 - r1, r2, r3 - r2];
        let mut planes = [Vec4::ZERO; 6];
        let mut count = 0;
        for p in candidates {
            let n = p.truncate();
            let len = n.length();
            // A zero or non-finite plane (the far plane at infinity) bounds nothing.
            if len > 1e-12 && len.is_finite() && p.w.is_finite() {
                planes[count] = p / len;
                count += 1;
            }
        }
        Frustum { planes, count }
    }

    /// Whether any part of `aabb` may be inside (conservative: a box outside near a corner can
    /// pass; a box inside never fails). Empty and non-finite boxes are outside.
    pub fn intersects(&self, aabb: &Aabb) -> bool {
        if aabb.is_empty() || !aabb.min.is_finite() || !aabb.max.is_finite() {
            return false;
        }
        self.planes[..self.count].iter().all(|p| {
            // The box corner farthest along the plane normal (the "p-vertex").
            let n = p.truncate();
            let corner = Vec3::select(n.cmpge(Vec3::ZERO), aabb.max, aabb.min);
            n.dot(corner) + p.w >= 0.0
        })
    }

    /// Whether any part of the sphere at `center` of `radius` may be inside (conservative like
    /// [`Frustum::intersects`]); non-finite spheres are outside.
    pub fn intersects_sphere(&self, center: Vec3, radius: f32) -> bool {
        if !center.is_finite() || !radius.is_finite() {
            return false;
        }
        self.planes[..self.count].iter().all(|p| p.truncate().dot(center) + p.w >= -radius)
    }

    /// Number of planes in use (5 for an infinite perspective, 6 for an orthographic box).
    pub fn plane_count(&self) -> usize {
        self.count
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Camera;

    fn camera() -> Camera {
        Camera {
            eye: Vec3::new(0.0, 0.0, 5.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_y: 1.0,
            near: 0.1,
            orthographic: false,
        }
    }

    fn cube(center: Vec3) -> Aabb {
        Aabb::new(center - Vec3::splat(0.5), center + Vec3::splat(0.5))
    }

    #[test]
    fn infinite_reversed_z_perspective_has_five_planes() {
        assert_eq!(Frustum::from_clip(&camera().view_projection(1.0)).plane_count(), 5);
    }

    #[test]
    fn boxes_in_front_are_kept_and_behind_or_aside_are_culled() {
        let f = Frustum::from_clip(&camera().view_projection(1.0));
        assert!(f.intersects(&cube(Vec3::ZERO)));
        assert!(f.intersects(&cube(Vec3::new(0.0, 0.0, -1e6))), "no far plane");
        assert!(!f.intersects(&cube(Vec3::new(0.0, 0.0, 10.0))), "behind the camera");
        assert!(!f.intersects(&cube(Vec3::new(50.0, 0.0, 0.0))), "far to the right");
        assert!(!f.intersects(&cube(Vec3::new(0.0, -50.0, 0.0))), "far below");
    }

    #[test]
    fn box_straddling_a_plane_is_kept() {
        let f = Frustum::from_clip(&camera().view_projection(1.0));
        // The camera sees about +-2.7 units sideways at the origin.
        assert!(f.intersects(&Aabb::new(Vec3::new(2.0, -0.5, -0.5), Vec3::new(10.0, 0.5, 0.5))));
    }

    #[test]
    fn orthographic_box_has_six_planes_and_culls_beyond_its_depth() {
        let clip = Mat4::orthographic_rh(-1.0, 1.0, -1.0, 1.0, 0.0, 10.0)
            * Mat4::look_at_rh(Vec3::Z * 5.0, Vec3::ZERO, Vec3::Y);
        let f = Frustum::from_clip(&clip);
        assert_eq!(f.plane_count(), 6);
        assert!(f.intersects(&cube(Vec3::ZERO)));
        assert!(!f.intersects(&cube(Vec3::new(0.0, 0.0, -20.0))));
    }

    #[test]
    fn empty_and_nan_boxes_are_outside() {
        let f = Frustum::from_clip(&camera().view_projection(1.0));
        assert!(!f.intersects(&Aabb::EMPTY));
        assert!(!f.intersects(&Aabb { min: Vec3::NAN, max: Vec3::ONE }));
    }
}
