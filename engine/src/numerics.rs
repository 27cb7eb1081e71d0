//! Numerically safe building blocks for view matrices and rotations.
//!
//! Each function has a defined, finite answer for its degenerate inputs (coincident points,
//! parallel or opposite vectors, zero or non-finite quaternions), so callers never need to
//! special-case them and NaN never reaches a transform.

use glam::{Mat4, Quat, Vec3};

/// Below this squared sine of the angle between two unit vectors, they count as parallel:
/// a cross product that short has lost most of its significant bits to rounding.
const PARALLEL_SIN_SQ: f32 = 1e-8;
/// `1 - cos` below which two unit quaternions are interpolated linearly: `sin(theta)` would be
/// divided by a value this close to zero.
const SLERP_LINEAR_THRESHOLD: f32 = 1e-5;
/// `1 + cos` below which two unit vectors count as opposite for [`rotation_arc`]: the half-way
/// formula's `w = 1 + cos` and cross product both vanish there and lose their direction.
const OPPOSITE_THRESHOLD: f32 = 1e-6;

/// A right-handed world-to-view matrix looking from `eye` at `target` (like
/// [`Mat4::look_at_rh`]).
///
/// `None` when `eye == target` (there is no view direction) or any input is non-finite.
/// When `up` is zero or parallel to the view direction, the world axis least aligned with the
/// view serves as up instead, so the result is always finite and orthonormal.
pub fn look_at_safe(eye: Vec3, target: Vec3, up: Vec3) -> Option<Mat4> {
    if !(eye.is_finite() && target.is_finite() && up.is_finite()) {
        return None;
    }
    // `try_normalize` also rejects a difference that overflowed to infinity.
    let forward = (target - eye).try_normalize()?;
    let up = up
        .try_normalize()
        .filter(|u| forward.cross(*u).length_squared() > PARALLEL_SIN_SQ)
        .unwrap_or_else(|| least_aligned_axis(forward));
    let view = Mat4::look_to_rh(eye, forward, up);
    view.is_finite().then_some(view)
}

/// The unit world axis with the smallest absolute dot product with `v`, which is at least
/// 54.7 degrees away from it for any unit `v`.
fn least_aligned_axis(v: Vec3) -> Vec3 {
    let a = v.abs();
    if a.x <= a.y && a.x <= a.z {
        Vec3::X
    } else if a.y <= a.z {
        Vec3::Y
    } else {
        Vec3::Z
    }
}

/// `q` scaled to unit length; the identity when `q` is zero or non-finite.
///
/// Divides by the largest component first, so quaternions whose squared length would
/// underflow (components near 1e-20) or overflow (near 1e20) still normalise.
pub fn renormalize(q: Quat) -> Quat {
    let v = glam::Vec4::from(q);
    // Checked first: `max_element` would skip a NaN component.
    if !v.is_finite() {
        return Quat::IDENTITY;
    }
    let largest = v.abs().max_element();
    if largest == 0.0 {
        return Quat::IDENTITY;
    }
    let scaled = v / largest;
    Quat::from_vec4(scaled / scaled.length())
}

/// Spherical interpolation from `a` (at `t = 0`) to `b` (at `t = 1`) along the shorter arc.
///
/// Inputs are renormalised first. `b` and `-b` are the same rotation, so `slerp_shortest(q,
/// -q, t)` is `q` for every `t`. Nearly equal inputs fall back to normalised linear
/// interpolation; a non-finite `t` gives `a`. The result is always unit length.
pub fn slerp_shortest(a: Quat, b: Quat, t: f32) -> Quat {
    let a = renormalize(a);
    let mut b = renormalize(b);
    if !t.is_finite() {
        return a;
    }
    let mut cos = a.dot(b);
    if cos < 0.0 {
        b = -b;
        cos = -cos;
    }
    let cos = cos.min(1.0);
    if 1.0 - cos < SLERP_LINEAR_THRESHOLD {
        return renormalize(a + (b - a) * t);
    }
    let theta = cos.acos();
    let sin = theta.sin();
    let wa = ((1.0 - t) * theta).sin() / sin;
    let wb = (t * theta).sin() / sin;
    renormalize(a * wa + b * wb)
}

/// The shortest rotation taking the direction of `from` to the direction of `to`.
///
/// Opposite vectors give the 180-degree turn about an axis perpendicular to `from`; a zero
/// or non-finite input gives the identity. The result is a unit quaternion.
pub fn rotation_arc(from: Vec3, to: Vec3) -> Quat {
    let (Some(from), Some(to)) = (from.try_normalize(), to.try_normalize()) else {
        return Quat::IDENTITY;
    };
    let cos = from.dot(to);
    if 1.0 + cos < OPPOSITE_THRESHOLD {
        // Any perpendicular axis works; `any_orthonormal_vector` picks one stably.
        return Quat::from_axis_angle(from.any_orthonormal_vector(), std::f32::consts::PI);
    }
    // The half-way rotation: (from x to, 1 + from . to) is twice cos(theta/2) times the
    // answer, and normalising removes that factor without any trigonometry.
    let axis = from.cross(to);
    renormalize(Quat::from_xyzw(axis.x, axis.y, axis.z, 1.0 + cos))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn assert_orthonormal(m: &Mat4) {
        let r = glam::Mat3::from_mat4(*m);
        for (i, a) in [r.x_axis, r.y_axis, r.z_axis].iter().enumerate() {
            assert!((a.length() - 1.0).abs() < 1e-5, "column {i} of {m}");
        }
        assert!(r.x_axis.dot(r.y_axis).abs() < 1e-5);
        assert!(r.y_axis.dot(r.z_axis).abs() < 1e-5);
        assert!(r.z_axis.dot(r.x_axis).abs() < 1e-5);
        assert!((r.determinant() - 1.0).abs() < 1e-5, "handedness of {m}");
    }

    #[test]
    fn look_at_with_up_parallel_to_view_direction_is_finite_and_orthonormal() {
        let eye = Vec3::new(0.0, 10.0, 0.0);
        for up in [Vec3::Y, Vec3::NEG_Y, Vec3::new(0.0, 1e-30, 0.0), Vec3::ZERO] {
            let view = look_at_safe(eye, Vec3::ZERO, up).expect("a defined view");
            assert!(view.is_finite(), "up {up}");
            assert_orthonormal(&view);
            // The target still lies straight ahead, down -Z in view space.
            assert!(view.transform_point3(Vec3::ZERO).abs_diff_eq(Vec3::new(0.0, 0.0, -10.0), 1e-5));
        }
    }

    #[test]
    fn look_at_matches_glam_for_ordinary_input() {
        let (eye, target) = (Vec3::new(1.0, 2.0, 3.0), Vec3::new(-2.0, 0.5, 1.0));
        let ours = look_at_safe(eye, target, Vec3::Y).unwrap();
        assert!(ours.abs_diff_eq(Mat4::look_at_rh(eye, target, Vec3::Y), 1e-6));
    }

    #[test]
    fn look_at_with_eye_equal_to_target_or_non_finite_input_is_rejected() {
        assert_eq!(look_at_safe(Vec3::ONE, Vec3::ONE, Vec3::Y), None);
        assert_eq!(look_at_safe(Vec3::NAN, Vec3::ZERO, Vec3::Y), None);
        assert_eq!(look_at_safe(Vec3::ZERO, Vec3::INFINITY, Vec3::Y), None);
        assert_eq!(look_at_safe(Vec3::ZERO, Vec3::X, Vec3::splat(f32::NAN)), None);
        // Finite points whose difference overflows have no usable direction either.
        assert_eq!(look_at_safe(Vec3::splat(-3e38), Vec3::splat(3e38), Vec3::Y), None);
    }

    #[test]
    fn renormalize_falls_back_to_identity_for_zero_and_non_finite() {
        assert_eq!(renormalize(Quat::from_xyzw(0.0, 0.0, 0.0, 0.0)), Quat::IDENTITY);
        assert_eq!(renormalize(Quat::from_xyzw(f32::NAN, 0.0, 0.0, 1.0)), Quat::IDENTITY);
        assert_eq!(renormalize(Quat::from_xyzw(f32::INFINITY, 0.0, 0.0, 1.0)), Quat::IDENTITY);
    }

    #[test]
    fn renormalize_handles_tiny_and_huge_quaternions() {
        for scale in [1e-30, 1e-20, 1.0, 1e20, 1e30] {
            let q = renormalize(Quat::from_xyzw(1.0, 2.0, -2.0, 4.0) * scale);
            assert!(q.is_finite() && q.is_normalized(), "scale {scale}: {q}");
            assert!((q.w - 0.8).abs() < 1e-6);
        }
    }

    #[test]
    fn slerp_between_q_and_minus_q_stays_on_that_rotation() {
        let q = Quat::from_euler(glam::EulerRot::YXZ, 0.7, -0.3, 1.9);
        for t in [0.0, 0.25, 0.5, 1.0, 2.0] {
            let s = slerp_shortest(q, -q, t);
            assert!(s.is_finite() && s.is_normalized(), "t {t}: {s}");
            assert!(s.dot(q).abs() > 1.0 - 1e-6, "t {t}: {s} vs {q}");
        }
    }

    #[test]
    fn slerp_takes_the_shorter_arc_at_constant_speed() {
        let a = Quat::IDENTITY;
        // -b is b's rotation expressed in the other hemisphere: 90 degrees about Y either way.
        let b = -Quat::from_rotation_y(std::f32::consts::FRAC_PI_2);
        let half = slerp_shortest(a, b, 0.5);
        let expected = Quat::from_rotation_y(std::f32::consts::FRAC_PI_4);
        assert!(half.dot(expected).abs() > 1.0 - 1e-6, "{half}");
        assert_eq!(slerp_shortest(a, b, f32::NAN), a);
    }

    #[test]
    fn rotation_arc_between_opposite_vectors_turns_half_way_round() {
        for from in [Vec3::X, Vec3::NEG_Y, Vec3::new(1.0, 2.0, -3.0), Vec3::new(0.0, 1e-20, 1.0)] {
            let to = -from;
            let q = rotation_arc(from, to);
            assert!(q.is_finite() && q.is_normalized(), "{from}: {q}");
            let mapped = q * from.normalize();
            assert!(mapped.abs_diff_eq(to.normalize(), 1e-5), "{from} went to {mapped}");
        }
    }

    #[test]
    fn rotation_arc_maps_from_onto_to() {
        let pairs = [
            (Vec3::X, Vec3::Y),
            (Vec3::new(1.0, 2.0, 3.0), Vec3::new(-3.0, 0.5, 2.0)),
            (Vec3::Z, Vec3::new(1e-4, 0.0, -1.0)),
            (Vec3::Y, Vec3::Y * 7.0),
        ];
        for (from, to) in pairs {
            let q = rotation_arc(from, to);
            assert!(q.is_normalized(), "{q}");
            assert!((q * from.normalize()).abs_diff_eq(to.normalize(), 1e-3), "{from} -> {to}");
        }
    }

    #[test]
    fn rotation_arc_of_zero_or_non_finite_vector_is_identity() {
        assert_eq!(rotation_arc(Vec3::ZERO, Vec3::X), Quat::IDENTITY);
        assert_eq!(rotation_arc(Vec3::X, Vec3::ZERO), Quat::IDENTITY);
        assert_eq!(rotation_arc(Vec3::NAN, Vec3::X), Quat::IDENTITY);
    }
}
