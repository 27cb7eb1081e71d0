//! A perspective camera in the engine's clip conventions, and an orbit
//! controller to drive it.
//!
//! Clip space is the one the renderer consumes directly: depth 0..1,
//! reversed (near = 1, infinitely far = 0) with no far plane, and clip y
//! pointing down the screen. The y flip keeps counter-clockwise front faces
//! counter-clockwise in framebuffer terms.

mod fly;
mod orbit;

pub use fly::{FlyController, FlyInput};
pub use orbit::OrbitController;

use crate::math::Aabb;
use glam::{Mat4, Vec3};

/// Smallest near distance accepted, so the projection stays invertible.
const MIN_NEAR: f32 = 1e-5;
/// The field of view stays strictly inside (0, pi).
const MIN_FOV: f32 = 1e-3;

/// A right-handed, Y-up camera: perspective, or orthographic with the view a perspective one
/// has at the target's distance (so toggling keeps what is framed).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Position in world space.
    pub eye: Vec3,
    /// Point looked at.
    pub target: Vec3,
    /// Approximate up direction; replaced when parallel to the view.
    pub up: Vec3,
    /// Vertical field of view in radians.
    pub fov_y: f32,
    /// Distance of the near plane; there is no far plane.
    pub near: f32,
    /// Orthographic: parallel rays, a view `2 * |target - eye| * tan(fov_y / 2)` high.
    pub orthographic: bool,
}

impl Default for Camera {
    /// At (0, 0, 5) looking at the origin, 60 degrees vertical.
    fn default() -> Self {
        Camera {
            eye: Vec3::new(0.0, 0.0, 5.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_y: 60f32.to_radians(),
            near: 0.01,
            orthographic: false,
        }
    }
}

impl Camera {
    /// Unit view direction; -Z when eye and target coincide.
    pub fn forward(&self) -> Vec3 {
        (self.target - self.eye).try_normalize().unwrap_or(Vec3::NEG_Z)
    }

    /// Moves the camera to `eye`, looking at `target`, and returns true; when the two
    /// coincide (no view direction) or either is non-finite, returns false and keeps the
    /// previous view.
    ///
    /// Use this rather than writing the fields when the points come from user input or
    /// animation: [`Camera::view`] of a camera with `eye == target` silently looks down -Z.
    pub fn look_at(&mut self, eye: Vec3, target: Vec3) -> bool {
        if crate::numerics::look_at_safe(eye, target, Vec3::Y).is_none() {
            return false;
        }
        self.eye = eye;
        self.target = target;
        true
    }

    /// World-to-view matrix (right-handed look-at, camera looks down -Z).
    ///
    /// When `up` is parallel to the view direction (looking straight down,
    /// say), another axis serves as up, so the matrix stays finite.
    pub fn view(&self) -> Mat4 {
        let forward = self.forward();
        let up = [self.up, Vec3::Y, Vec3::Z, Vec3::X]
            .into_iter()
            .find(|u| forward.cross(*u).length_squared() > 1e-8)
            .unwrap_or(Vec3::Y);
        Mat4::look_to_rh(self.eye, forward, up)
    }

    /// View-to-clip matrix: reversed-Z, infinite far plane, depth 0..1, clip
    /// y down. A point at `near` maps to depth 1, infinity to 0.
    ///
    /// A non-positive or non-finite `aspect` is treated as 1, and `fov_y` and
    /// `near` are clamped to usable values.
    ///
    /// Orthographic: reversed-Z too, over [`Camera::ortho_depth`] on both sides of the eye (what
    /// is behind the eye shows: the eye only says which way is forward).
    pub fn projection(&self, aspect: f32) -> Mat4 {
        let aspect = if aspect.is_finite() && aspect > 0.0 { aspect } else { 1.0 };
        let fov = sanitize_fov(self.fov_y);
        let near = self.clip_near();
        let mut m = if self.orthographic {
            let half_height = self.ortho_half_height();
            let (w, h, depth) = (half_height * aspect, half_height, self.ortho_depth());
            // glam maps -near to depth 0 and -far to 1: near = depth, far = -depth reverses it.
            Mat4::orthographic_rh(-w, w, -h, h, depth, -depth)
        } else {
            Mat4::perspective_infinite_reverse_rh(fov, aspect, near)
        };
        // Clip y down: negating the y scale flips the image upright on a
        // y-down framebuffer.
        m.y_axis.y = -m.y_axis.y;
        m
    }

    /// The near distance the perspective projection uses: `near`, made finite and at least
    /// [`MIN_NEAR`].
    pub fn clip_near(&self) -> f32 {
        if self.near.is_finite() {
            self.near.max(MIN_NEAR)
        } else {
            MIN_NEAR
        }
    }

    /// Half the height of the orthographic view: the perspective view's at the target.
    pub fn ortho_half_height(&self) -> f32 {
        let distance = self.eye.distance(self.target);
        let distance = if distance.is_finite() { distance.clamp(MIN_NEAR, 1e7) } else { 1.0 };
        distance * (sanitize_fov(self.fov_y) * 0.5).tan()
    }

    /// How far in front of and behind the eye an orthographic view reaches: a thousand times
    /// the target's distance (at least 1 km), which keeps float depth steps under a
    /// thousandth of that distance.
    pub fn ortho_depth(&self) -> f32 {
        let distance = self.eye.distance(self.target);
        if distance.is_finite() {
            (distance * 1000.0).clamp(1000.0, 1e9)
        } else {
            1000.0
        }
    }

    /// `projection(aspect) * view()`.
    pub fn view_projection(&self, aspect: f32) -> Mat4 {
        self.projection(aspect) * self.view()
    }

    /// A camera looking along `view_dir` at `aabb`'s bounding sphere, far
    /// enough that the sphere fits the vertical field of view with a 10%
    /// margin (for aspect ratios of at least 1 it then fits horizontally too).
    /// An empty box frames the unit sphere at the origin.
    pub fn framing(aabb: &Aabb, fov_y: f32, view_dir: Vec3) -> Camera {
        let (center, radius) = if aabb.is_empty() || !aabb.min.is_finite() || !aabb.max.is_finite() {
            (Vec3::ZERO, 1.0)
        } else {
            // A flat or single-point box still needs some distance.
            (aabb.center(), aabb.bounding_radius().max(1e-3))
        };
        let fov_y = sanitize_fov(fov_y);
        let dir = view_dir.try_normalize().unwrap_or(Vec3::NEG_Z);
        let distance = 1.1 * radius / (fov_y * 0.5).sin();
        Camera {
            eye: center - dir * distance,
            target: center,
            up: Vec3::Y,
            fov_y,
            // Infinite reversed-Z keeps precision, so a near plane well in
            // front of the object costs nothing and allows zooming in.
            near: (radius * 0.01).max(MIN_NEAR),
            orthographic: false,
        }
    }
}

fn sanitize_fov(fov: f32) -> f32 {
    if fov.is_finite() {
        fov.clamp(MIN_FOV, std::f32::consts::PI - MIN_FOV)
    } else {
        60f32.to_radians()
    }
}

#[cfg(test)]
mod tests;
