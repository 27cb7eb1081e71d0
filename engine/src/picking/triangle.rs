//! The watertight ray/triangle test of Woop, Benthin and Wald 2013.

use super::Ray;
use glam::Vec3;

/// The per-ray part of the watertight test: the ray shear-transformed so it runs along +Z.
///
/// Woop, Benthin, Wald 2013, "Watertight Ray/Triangle Intersection" (JCGT 2(1)): after the
/// shear the test is a 2D point-in-triangle test at the origin, where each edge function is
/// evaluated identically for the two triangles sharing the edge, so a ray through a shared
/// edge or vertex can't slip through both.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ShearedRay {
    origin: Vec3,
    /// Axis permutation: `kz` is the dominant direction axis.
    k: [usize; 3],
    shear: Vec3,
}

impl ShearedRay {
    pub(crate) fn new(ray: &Ray) -> ShearedRay {
        let d = ray.direction();
        let kz = d.abs().max_position();
        let mut kx = (kz + 1) % 3;
        let mut ky = (kx + 1) % 3;
        // Swapping keeps the triangle's winding, so the sign test below needs no culling case.
        if d[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        // `d[kz]` is the largest component of a non-zero vector, so only a direction near
        // f32::MIN_POSITIVE (an object-space ray under an extreme scale) can overflow here; the
        // finiteness checks on the result reject that case.
        let shear = Vec3::new(d[kx] / d[kz], d[ky] / d[kz], 1.0 / d[kz]);
        ShearedRay { origin: ray.origin(), k: [kx, ky, kz], shear }
    }

    /// The hit with triangle `(a, b, c)` at `t` in `[0, t_max]`, with the barycentric weights
    /// of `a`, `b` and `c`. Zero-area triangles (as seen along the ray, which includes every
    /// degenerate one) and edge-on triangles miss.
    pub(crate) fn intersect(&self, [a, b, c]: [Vec3; 3], t_max: f32) -> Option<(f32, Vec3)> {
        let [kx, ky, kz] = self.k;
        let s = self.shear;
        let (a, b, c) = (a - self.origin, b - self.origin, c - self.origin);
        let (ax, ay) = (a[kx] - s.x * a[kz], a[ky] - s.y * a[kz]);
        let (bx, by) = (b[kx] - s.x * b[kz], b[ky] - s.y * b[kz]);
        let (cx, cy) = (c[kx] - s.x * c[kz], c[ky] - s.y * c[kz]);
        let mut u = cx * by - cy * bx;
        let mut v = ax * cy - ay * cx;
        let mut w = bx * ay - by * ax;
        // An exactly zero edge function may be a rounding casualty; the paper re-evaluates in
        // double precision so the edge is decided the same way from both sides.
        if u == 0.0 || v == 0.0 || w == 0.0 {
            let f = |p: f32, q: f32, r: f32, s: f32| (p as f64 * q as f64 - r as f64 * s as f64) as f32;
            u = f(cx, by, cy, bx);
            v = f(ax, cy, ay, cx);
            w = f(bx, ay, by, ax);
        }
        if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
            return None;
        }
        let det = u + v + w;
        // Zero: the triangle is degenerate or edge-on, and dividing by it would give NaN.
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let t_scaled = u * (s.z * a[kz]) + v * (s.z * b[kz]) + w * (s.z * c[kz]);
        let t = t_scaled / det;
        let weights = Vec3::new(u, v, w) / det;
        // Also rejects NaN and infinity from overflowing inputs, even with an infinite `t_max`.
        (t.is_finite() && (0.0..=t_max).contains(&t) && weights.is_finite()).then_some((t, weights))
    }
}
