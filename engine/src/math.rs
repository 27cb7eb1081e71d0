//! Bounding volumes on top of [`glam`].

use glam::{Mat4, Vec3};

/// An axis-aligned bounding box.
///
/// The empty box has `min = +inf`, `max = -inf`, so extending it by any point
/// yields exactly that point, and the union with it is the identity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Smallest corner.
    pub min: Vec3,
    /// Largest corner.
    pub max: Vec3,
}

impl Default for Aabb {
    fn default() -> Self {
        Aabb::EMPTY
    }
}

impl Aabb {
    /// The box that contains nothing.
    pub const EMPTY: Aabb = Aabb { min: Vec3::INFINITY, max: Vec3::NEG_INFINITY };

    /// A box from two corners, in any order.
    pub fn new(a: Vec3, b: Vec3) -> Aabb {
        Aabb { min: a.min(b), max: a.max(b) }
    }

    /// The smallest box holding every finite point of `points`.
    pub fn from_points(points: impl IntoIterator<Item = Vec3>) -> Aabb {
        let mut aabb = Aabb::EMPTY;
        for p in points {
            aabb.extend(p);
        }
        aabb
    }

    /// True when the box contains no point (any `min` component above `max`).
    pub fn is_empty(&self) -> bool {
        self.min.cmpgt(self.max).any()
    }

    /// Grows the box to contain `point`. Non-finite points are ignored, so a
    /// box never picks up NaN or infinite bounds from bad data.
    pub fn extend(&mut self, point: Vec3) {
        if point.is_finite() {
            self.min = self.min.min(point);
            self.max = self.max.max(point);
        }
    }

    /// The smallest box holding both boxes.
    pub fn union(&self, other: &Aabb) -> Aabb {
        Aabb { min: self.min.min(other.min), max: self.max.max(other.max) }
    }

    /// Middle point; the origin for an empty box.
    pub fn center(&self) -> Vec3 {
        if self.is_empty() {
            Vec3::ZERO
        } else {
            (self.min + self.max) * 0.5
        }
    }

    /// Full size along each axis (`max - min`); zero for an empty box.
    pub fn extent(&self) -> Vec3 {
        if self.is_empty() {
            Vec3::ZERO
        } else {
            self.max - self.min
        }
    }

    /// Radius of the sphere around [`Aabb::center`] that holds the box.
    pub fn bounding_radius(&self) -> f32 {
        self.extent().length() * 0.5
    }

    /// The eight corners (bit 0 of the index picks max x, bit 1 max y, bit 2 max z).
    pub fn corners(&self) -> [Vec3; 8] {
        std::array::from_fn(|i| {
            Vec3::new(
                if i & 1 == 0 { self.min.x } else { self.max.x },
                if i & 2 == 0 { self.min.y } else { self.max.y },
                if i & 4 == 0 { self.min.z } else { self.max.z },
            )
        })
    }

    /// The box of this box transformed by `m`.
    ///
    /// Arvo's method ("Transforming Axis-Aligned Bounding Boxes", Graphics
    /// Gems 1990): each output axis takes the min/max of every matrix term
    /// independently, which is exact for affine transforms, without
    /// transforming all eight corners.
    pub fn transformed(&self, m: &Mat4) -> Aabb {
        if self.is_empty() {
            // 0 * inf would be NaN below.
            return Aabb::EMPTY;
        }
        let translation = m.w_axis.truncate();
        let mut min = translation;
        let mut max = translation;
        for (j, column) in [m.x_axis, m.y_axis, m.z_axis].iter().enumerate() {
            let a = column.truncate() * self.min[j];
            let b = column.truncate() * self.max[j];
            min += a.min(b);
            max += a.max(b);
        }
        Aabb { min, max }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Quat;

    #[test]
    fn empty_box_is_empty_and_extending_gives_the_point() {
        assert!(Aabb::EMPTY.is_empty());
        let mut b = Aabb::EMPTY;
        b.extend(Vec3::new(1.0, 2.0, 3.0));
        assert!(!b.is_empty());
        assert_eq!(b.min, b.max);
        assert_eq!(b.extent(), Vec3::ZERO);
    }

    #[test]
    fn extend_ignores_non_finite_points() {
        let b = Aabb::from_points([Vec3::NAN, Vec3::ONE, Vec3::splat(f32::INFINITY)]);
        assert_eq!(b, Aabb::new(Vec3::ONE, Vec3::ONE));
        assert!(Aabb::from_points([Vec3::NAN]).is_empty());
    }

    #[test]
    fn union_with_empty_is_identity() {
        let b = Aabb::new(Vec3::ZERO, Vec3::ONE);
        assert_eq!(b.union(&Aabb::EMPTY), b);
        assert_eq!(Aabb::EMPTY.union(&b), b);
    }

    #[test]
    fn center_and_extent_of_box() {
        let b = Aabb::new(Vec3::new(-1.0, 0.0, 2.0), Vec3::new(3.0, 2.0, 4.0));
        assert_eq!(b.center(), Vec3::new(1.0, 1.0, 3.0));
        assert_eq!(b.extent(), Vec3::new(4.0, 2.0, 2.0));
    }

    #[test]
    fn transformed_matches_transforming_all_corners() {
        let b = Aabb::new(Vec3::new(-1.0, -2.0, -0.5), Vec3::new(2.0, 1.0, 3.0));
        let m = Mat4::from_scale_rotation_translation(
            Vec3::new(2.0, -1.0, 0.5),
            Quat::from_euler(glam::EulerRot::XYZ, 0.3, -1.1, 2.0),
            Vec3::new(5.0, -3.0, 1.0),
        );
        let expected = Aabb::from_points(b.corners().map(|c| m.transform_point3(c)));
        let got = b.transformed(&m);
        assert!(got.min.abs_diff_eq(expected.min, 1e-4), "{got:?} vs {expected:?}");
        assert!(got.max.abs_diff_eq(expected.max, 1e-4), "{got:?} vs {expected:?}");
    }

    #[test]
    fn transformed_empty_box_stays_empty() {
        assert!(Aabb::EMPTY.transformed(&Mat4::from_scale(Vec3::ZERO)).is_empty());
    }
}
