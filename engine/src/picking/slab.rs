//! The robust ray/box slab test.

use super::Ray;
use crate::math::Aabb;

/// Bound on the relative error of `n` chained f32 operations (PBRT's `gamma(n)`):
/// `n * eps / (1 - n * eps)` with `eps` the unit roundoff, half of [`f32::EPSILON`].
pub const fn gamma(n: u32) -> f32 {
    let n_eps = n as f32 * (f32::EPSILON * 0.5);
    n_eps / (1.0 - n_eps)
}

/// Factor on each slab's exit distance that makes the test conservative.
///
/// Ize 2013, "Robust BVH Ray Traversal", section 3: `(bound - origin) * inv_direction` is off
/// by at most `gamma(3)` relatively in both entry and exit, so padding the exit by
/// `1 + 2 * gamma(3)` ensures a ray that truly touches the box is never rejected by rounding.
const EXIT_PADDING: f32 = 1.0 + 2.0 * gamma(3);

/// The parameter interval `(t_entry, t_exit)` where `ray` is inside `aabb`, clipped to
/// `[0, t_max]`, or `None` when the ray misses the box within that range.
///
/// `t_entry` is 0 when the origin is inside; `t_exit` is padded (see Ize 2013), so it may
/// slightly exceed the exact exit but never `t_max`. The box is closed: touching an edge or a
/// corner hits. An empty box, a NaN bound or a NaN `t_max` never hits.
///
/// Convention for a ray parallel to a slab: it hits when its origin is strictly between the
/// two planes and misses when strictly outside. When the origin lies exactly on one of the
/// planes, the slab gives `0 * inf = NaN`, and any NaN slab is a miss, whichever sign the
/// zero direction component has. (A ray sliding along a face sees that face edge-on, which
/// a picker should not report anyway.)
pub fn ray_aabb(ray: &Ray, aabb: &Aabb, t_max: f32) -> Option<(f32, f32)> {
    if aabb.is_empty() {
        return None;
    }
    let bounds = [aabb.min, aabb.max];
    let (origin, inv, sign) = (ray.origin(), ray.inv_direction(), ray.sign());
    let mut t_entry = 0.0f32;
    let mut t_exit = t_max;
    for axis in 0..3 {
        // Williams et al. 2005: the sign bit picks which bound is entered first, so no
        // per-axis swap is needed and infinite reciprocals order themselves correctly.
        let near = (bounds[sign[axis]][axis] - origin[axis]) * inv[axis];
        let far = (bounds[1 - sign[axis]][axis] - origin[axis]) * inv[axis] * EXIT_PADDING;
        if near.is_nan() || far.is_nan() {
            return None;
        }
        t_entry = t_entry.max(near);
        t_exit = t_exit.min(far);
    }
    // Written so a NaN `t_max` (which `min` above would have dropped) also misses.
    if t_entry <= t_exit && t_entry <= t_max {
        Some((t_entry, t_exit))
    } else {
        None
    }
}
