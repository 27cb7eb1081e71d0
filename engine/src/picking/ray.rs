//! Rays with the per-ray constants the slab and triangle tests need, and the ray under a pixel.

use glam::{Mat4, Vec3, Vec4};

/// A half-line `origin + t * direction`, `t >= 0`, that is always finite.
///
/// The fields are private so the reciprocal and sign bits can never disagree with the
/// direction, and so a NaN ray cannot be built at all: every constructor returns `None`
/// instead.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    origin: Vec3,
    direction: Vec3,
    inv_direction: Vec3,
    sign: [usize; 3],
}

impl Ray {
    /// A ray from `origin` along `direction`, normalised here so `t` is a distance.
    ///
    /// `None` for a non-finite input or a direction too short to normalise.
    pub fn new(origin: Vec3, direction: Vec3) -> Option<Ray> {
        Ray::with_direction(origin, direction.try_normalize()?)
    }

    /// A ray keeping `direction`'s length, so `t` means the same point as on the ray this one
    /// was transformed from (the object-space rays of picking).
    pub(crate) fn with_direction(origin: Vec3, direction: Vec3) -> Option<Ray> {
        if !origin.is_finite() || !direction.is_finite() || direction == Vec3::ZERO {
            return None;
        }
        // Williams et al. 2005, "An Efficient and Robust Ray-Box Intersection Algorithm": a zero
        // component gives an infinite reciprocal whose sign follows the zero's sign, so +0.0 and
        // -0.0 each pick a consistent near/far bound. The sign bit is taken from the
        // reciprocal, not from `direction < 0.0`, which is false for -0.0.
        let inv_direction = direction.recip();
        let sign = [0, 1, 2].map(|axis| inv_direction[axis].is_sign_negative() as usize);
        Some(Ray { origin, direction, inv_direction, sign })
    }

    /// Where the ray starts.
    pub fn origin(&self) -> Vec3 {
        self.origin
    }

    /// The direction; unit length unless built internally from a transformed ray.
    pub fn direction(&self) -> Vec3 {
        self.direction
    }

    /// Component-wise `1 / direction`; an axis the ray is parallel to is +-infinity.
    pub fn inv_direction(&self) -> Vec3 {
        self.inv_direction
    }

    /// Per axis, 1 when the reciprocal direction is negative (including -infinity from -0.0).
    pub fn sign(&self) -> [usize; 3] {
        self.sign
    }

    /// The point at parameter `t`.
    pub fn at(&self, t: f32) -> Vec3 {
        self.origin + self.direction * t
    }

    /// The ray through framebuffer position (`x`, `y`) in pixels (origin top-left, y down;
    /// pass `x + 0.5` for a pixel centre), starting on the near plane.
    ///
    /// `projection` must use this engine's conventions ([`crate::Camera::projection`]):
    /// reversed-Z with depth 1 at the near plane, clip y down. `None` for a zero-size or
    /// non-finite viewport, a singular matrix, or any other non-finite result.
    pub fn from_screen(
        x: f32,
        y: f32,
        viewport_width: f32,
        viewport_height: f32,
        view: &Mat4,
        projection: &Mat4,
    ) -> Option<Ray> {
        if !(viewport_width > 0.0 && viewport_height > 0.0) {
            return None;
        }
        // Clip y points down like framebuffer y (see `Camera::projection`), so neither is negated.
        let ndc_x = 2.0 * x / viewport_width - 1.0;
        let ndc_y = 2.0 * y / viewport_height - 1.0;
        // Inverting the two matrices separately keeps the projection's tiny near-plane terms
        // away from a large camera translation.
        let view_from_clip = projection.inverse();
        let world_from_view = view.inverse();
        // Depth 0 is the point at infinity (w = 0 after unprojecting), so two finite depths
        // span the ray instead: the near plane (1) and twice the near distance (0.5).
        let unproject = |depth: f32| {
            let p = view_from_clip * Vec4::new(ndc_x, ndc_y, depth, 1.0);
            let point = world_from_view.transform_point3(p.truncate() / p.w);
            point.is_finite().then_some(point)
        };
        let near = unproject(1.0)?;
        let farther = unproject(0.5)?;
        Ray::new(near, farther - near)
    }
}
