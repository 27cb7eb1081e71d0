//! Which of a frame's lights it shades, and how a pixel finds the ones that reach it: one loop
//! over every light, or the froxel grid ([`ClusterGrid`]) a culling pass fills each frame.
//!
//! The shaded lights form one array: directional lights first (they reach every pixel, so they
//! never enter the grid), then point and spot lights in the frame's order. A point or spot light
//! whose reach (a bounding sphere, [`light_sphere`]) misses the camera's view lights no visible
//! surface and is left out; past [`MAX_LIGHTS`] the least important are.

use crate::camera::Camera;
use crate::frame::{FrameLight, FrameScene};
use crate::frustum::Frustum;
use crate::math::Aabb;
use crate::scene::LightKind;
use crate::settings::RenderSettings;
use glam::{Mat4, Vec3, Vec4};

/// Lights a frame shades at most: the size of the lit shaders' light buffer, and of the culling
/// pass's per-tile bit mask (`MAX_LIGHTS` in shaders-glsl/frame.glsl).
pub const MAX_LIGHTS: usize = 4096;

/// Point and spot lights in view from which a frame culls them into clusters. A single one
/// needs no lists: the loop over every light is its own cluster list. From two, each pixel
/// shades only those that reach its cluster (on lavapipe the demo's three lights take about
/// 0.9x the time of the loop over every light, `coal bench frame --lights 4` against the same
/// with `--set light_clusters=off`).
pub const MIN_CULLED_LIGHTS: usize = 2;

/// The largest range a light is shaded with: a light of infinite range reaches this far. Its
/// square stays a finite float.
pub const MAX_LIGHT_RANGE: f32 = 1e18;

/// The range a light is shaded with: at least a millimetre (a range of 0 or NaN lights
/// nothing), at most [`MAX_LIGHT_RANGE`].
pub fn shaded_range(light: &FrameLight) -> f32 {
    if light.range.is_nan() {
        1e-3
    } else {
        light.range.clamp(1e-3, MAX_LIGHT_RANGE)
    }
}

/// The world-space sphere a point or spot light's light stays inside (a spot's cone is bounded
/// tighter than its range's sphere); `None` for a directional light, which reaches everything.
pub fn light_sphere(light: &FrameLight) -> Option<(Vec3, f32)> {
    let range = shaded_range(light);
    match light.kind {
        LightKind::Directional => None,
        LightKind::Point => Some((light.position, range)),
        LightKind::Spot => {
            let cos = light.cos_outer.clamp(-1.0, 1.0);
            let dir = light.direction.normalize_or(Vec3::NEG_Y);
            Some(if cos <= 0.0 {
                // A cone of 180 degrees or more: the whole sphere.
                (light.position, range)
            } else if cos < std::f32::consts::FRAC_1_SQRT_2 {
                // Wider than 90 degrees: the sphere through the rim circle, centred on it.
                (light.position + dir * (range * cos), range * (1.0 - cos * cos).sqrt())
            } else {
                // Narrow: the smallest sphere through the apex and the rim.
                let r = range / (2.0 * cos);
                (light.position + dir * r, r)
            })
        }
    }
}

/// Whether every value a light is shaded with is finite (a NaN anywhere would reach pixels).
fn finite(light: &FrameLight) -> bool {
    light.radiance.is_finite()
        && light.direction.is_finite()
        && light.position.is_finite()
        && light.cos_inner.is_finite()
        && light.cos_outer.is_finite()
}

/// How a frame's lit shaders loop over lights.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum LightLoop {
    /// No light reaches the view: the shaders have no light loop, only ambient light.
    #[default]
    None,
    /// Every pixel loops over every shaded light.
    All,
    /// Every pixel loops over the directional lights, then over the point and spot lights of
    /// its cluster, which the culling pass lists.
    Clustered(ClusterGrid),
}

/// The lights a frame shades, in the order the shaders see them (none by default).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LightSelection {
    /// Indices into the frame's lights: the directional ones first, then the others in the
    /// frame's order.
    pub order: Vec<usize>,
    /// How many of `order` are directional.
    pub directional: usize,
    /// Point and spot lights left out because they reach nothing in view.
    pub out_of_view: usize,
    /// Lights left out, least important first, because more than [`MAX_LIGHTS`] reach the view.
    pub over_cap: usize,
    /// Lights left out for a non-finite position, direction, colour or cone.
    pub invalid: usize,
    /// How the shaders find the lights of a pixel.
    pub shading: LightLoop,
    /// Why the frame has no light-culling pass, when it has none.
    pub unculled: Option<String>,
}

impl LightSelection {
    /// The lights `frame` shades with `settings` at an output of `aspect`.
    pub fn new(frame: &FrameScene, settings: &RenderSettings, aspect: f32) -> LightSelection {
        let camera = &frame.camera;
        let frustum = Frustum::from_clip(&camera.view_projection(aspect));
        let (mut candidates, mut out_of_view, mut invalid) = (Vec::new(), 0, 0);
        for (i, light) in frame.lights.iter().enumerate() {
            match light_sphere(light) {
                _ if !finite(light) => invalid += 1,
                Some((center, radius)) if !frustum.intersects_sphere(center, radius) => out_of_view += 1,
                _ => candidates.push(i),
            }
        }
        let over_cap = candidates.len().saturating_sub(MAX_LIGHTS);
        if over_cap > 0 {
            let importance: Vec<f32> = frame.lights.iter().map(|l| importance(l, camera.eye)).collect();
            candidates.sort_by(|a, b| importance[*b].total_cmp(&importance[*a]).then(a.cmp(b)));
            candidates.truncate(MAX_LIGHTS);
        }
        let is_directional = |i: &usize| frame.lights[*i].kind == LightKind::Directional;
        candidates.sort_by_key(|i| (!is_directional(i), *i));
        let directional = candidates.iter().filter(|i| is_directional(i)).count();
        let local = &candidates[directional..];
        let (shading, unculled) = if candidates.is_empty() {
            (LightLoop::None, Some("no light reaches the view".to_owned()))
        } else {
            let grid =
                settings.light_clusters.map(|dims| ClusterGrid::new(camera, aspect, dims, &frame.bounds()));
            match unculled_reason(frame, settings, grid.as_ref(), local) {
                Some(reason) => (LightLoop::All, Some(reason)),
                None => (LightLoop::Clustered(grid.expect("a reason without a grid")), None),
            }
        };
        LightSelection { order: candidates, directional, out_of_view, over_cap, invalid, shading, unculled }
    }

    /// The point and spot lights of `order`.
    pub fn local(&self) -> &[usize] {
        &self.order[self.directional..]
    }

    /// Where frame light `light` is in the shaded array, if it is shaded.
    pub fn position(&self, light: usize) -> Option<usize> {
        self.order.iter().position(|&i| i == light)
    }
}

/// Why a frame with `local` point and spot lights in view does not cull them into `grid`: none
/// when culling can skip work at some pixel.
fn unculled_reason(
    frame: &FrameScene,
    settings: &RenderSettings,
    grid: Option<&ClusterGrid>,
    local: &[usize],
) -> Option<String> {
    let Some(grid) = grid else {
        return Some("light_clusters=off: every pixel loops over every light".to_owned());
    };
    if local.is_empty() {
        return Some(
            "no point or spot light reaches the view (directional lights reach every pixel)".to_owned(),
        );
    }
    if settings.force_passes {
        return None;
    }
    if local.len() < MIN_CULLED_LIGHTS {
        return Some(format!(
            "{} point or spot light{} in view, fewer than {MIN_CULLED_LIGHTS}: every pixel loops over {}",
            local.len(),
            if local.len() == 1 { "" } else { "s" },
            if local.len() == 1 { "it" } else { "them" }
        ));
    }
    let everywhere = local.iter().all(|&i| {
        light_sphere(&frame.lights[i])
            .is_some_and(|(center, radius)| grid.reaches_every_cluster(center, radius))
    });
    everywhere.then(|| "every point and spot light in view reaches every cluster".to_owned())
}

/// How much a light matters to this view, for choosing which to drop past the cap: its
/// brightest channel over the squared distance from the eye to its reach (at least 1 m).
fn importance(light: &FrameLight, eye: Vec3) -> f32 {
    match light_sphere(light) {
        None => f32::INFINITY,
        Some((center, radius)) => {
            let gap = (center.distance(eye) - radius).max(1.0);
            let value = light.radiance.max_element() / (gap * gap);
            if value.is_nan() {
                0.0
            } else {
                value
            }
        }
    }
}

/// The froxel grid of a view: tiles of the screen times depth slices, exponential in depth for
/// a perspective camera (each slice as deep as it is wide) and even for an orthographic one.
///
/// Clusters live in *cluster space*: the camera's view space with y pointing down the screen and
/// z the depth in front of the eye. shaders-glsl/clusters.glsl computes the same slices and
/// bounds from [`ClusterGrid::depth_params`] and [`ClusterGrid::view_params`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClusterGrid {
    /// Tiles across, tiles down, depth slices.
    pub dims: [u32; 3],
    /// World to cluster space.
    pub from_world: Mat4,
    /// The view's half-width and half-height per unit of depth (perspective), or in world
    /// units (orthographic).
    pub half_extent: [f32; 2],
    /// Parallel rays: slices are even in depth.
    pub orthographic: bool,
    /// The depth of the first slice's front and of the last slice's back. Perspective: the near
    /// plane, and the scene's farthest point.
    pub depth_range: [f32; 2],
}

impl ClusterGrid {
    /// The grid of `dims` for `camera` at `aspect`, reaching as deep as `bounds` (the scene's
    /// draws) go: no pixel lies deeper.
    pub fn new(camera: &Camera, aspect: f32, dims: [u32; 3], bounds: &Aabb) -> ClusterGrid {
        let projection = camera.projection(aspect);
        let view = camera.view();
        let from_world = Mat4::from_scale(Vec3::new(1.0, -1.0, -1.0)) * view;
        let half_extent = [1.0 / projection.x_axis.x, 1.0 / projection.y_axis.y.abs()];
        let depths = bounds_depths(&from_world, bounds);
        let depth_range = if camera.orthographic {
            let reach = camera.ortho_depth();
            let (lo, hi) = depths.map_or((-reach, reach), |(lo, hi)| (lo.max(-reach), hi.min(reach)));
            let hi = hi.max(lo + 1e-3 * lo.abs().max(1.0));
            [lo, hi]
        } else {
            let near = camera.clip_near();
            let far = depths.map_or(near * 1e3, |(_, hi)| hi * 1.001);
            [near, far.clamp(near * 2.0, (near * 2.0).max(1e7))]
        };
        ClusterGrid {
            dims: dims.map(|d| d.max(1)),
            from_world,
            half_extent,
            orthographic: camera.orthographic,
            depth_range,
        }
    }

    /// Clusters in all.
    pub fn count(&self) -> usize {
        self.dims.iter().map(|&d| d as usize).product()
    }

    /// `(scale, bias, orthographic, 0)`: a point at depth `z` is in slice
    /// `floor(scale * f(z) + bias)`, f the natural log (perspective) or the identity.
    pub fn depth_params(&self) -> [f32; 4] {
        let [lo, hi] = self.depth_range;
        let slices = self.dims[2] as f32;
        if self.orthographic {
            let scale = slices / (hi - lo);
            [scale, -lo * scale, 1.0, 0.0]
        } else {
            let scale = slices / (hi / lo).ln();
            [scale, -lo.ln() * scale, 0.0, 0.0]
        }
    }

    /// `(half width, half height, orthographic, 0)` of the view (see [`Self::half_extent`]).
    pub fn view_params(&self) -> [f32; 4] {
        [self.half_extent[0], self.half_extent[1], self.orthographic as u32 as f32, 0.0]
    }

    /// The slice of a point at depth `z` (clamped to the grid).
    pub fn slice_of(&self, z: f32) -> u32 {
        let [scale, bias, ortho, _] = self.depth_params();
        let f = if ortho != 0.0 { z } else { z.max(1e-30).ln() };
        let s = (scale * f + bias).floor();
        if s.is_nan() {
            0
        } else {
            s.clamp(0.0, (self.dims[2] - 1) as f32) as u32
        }
    }

    /// The depth where slice `k` begins (`k = dims[2]`: where the last one ends).
    pub fn slice_depth(&self, k: u32) -> f32 {
        let [scale, bias, ortho, _] = self.depth_params();
        let f = (k as f32 - bias) / scale;
        if ortho != 0.0 {
            f
        } else {
            f.exp()
        }
    }

    /// The cluster of a pixel at `uv` (0..1 across and down the output) and depth `z`.
    pub fn cluster_of(&self, uv: [f32; 2], z: f32) -> [u32; 3] {
        let tile = |u: f32, n: u32| ((u * n as f32).floor().max(0.0) as u32).min(n - 1);
        [tile(uv[0], self.dims[0]), tile(uv[1], self.dims[1]), self.slice_of(z)]
    }

    /// The cluster-space box around cluster `c` (a frustum piece, or a box when orthographic).
    pub fn bounds(&self, c: [u32; 3]) -> (Vec3, Vec3) {
        let (z0, z1) = (self.slice_depth(c[2]), self.slice_depth(c[2] + 1));
        let side = |i: usize| {
            let n = self.dims[i] as f32;
            let (a, b) = (2.0 * c[i] as f32 / n - 1.0, 2.0 * (c[i] + 1) as f32 / n - 1.0);
            let h = self.half_extent[i];
            if self.orthographic {
                (a * h, b * h)
            } else {
                // The tile's edges widen with depth: the extremes are at the slice's two ends.
                let ends = [a * h * z0, a * h * z1, b * h * z0, b * h * z1];
                (ends.iter().copied().fold(f32::MAX, f32::min), ends.iter().copied().fold(f32::MIN, f32::max))
            }
        };
        let ((x0, x1), (y0, y1)) = (side(0), side(1));
        (Vec3::new(x0, y0, z0), Vec3::new(x1, y1, z1))
    }

    /// The sphere at world `center` of `radius` in cluster space: `(x, y, z, radius)`.
    pub fn sphere(&self, center: Vec3, radius: f32) -> Vec4 {
        self.from_world.transform_point3(center).extend(radius)
    }

    /// At most how many clusters the culling pass lists `sphere` (cluster space, see
    /// [`Self::sphere`]) in: the tiles between its tangent planes through the eye times the
    /// slices its depth spans, each widened by one against rounding. Summed over a frame's lights
    /// it sizes the index list, which then never overflows.
    pub fn reach(&self, sphere: Vec4) -> u64 {
        let [z0, z1] = self.depth_range;
        let (c, r) = (sphere.truncate(), sphere.w);
        if !(c.is_finite() && r.is_finite()) {
            return self.count() as u64;
        }
        if c.z + r < z0 || c.z - r > z1 {
            return 0;
        }
        let slices = |lo: f32, hi: f32| {
            let (a, b) = (self.slice_of(lo), self.slice_of(hi));
            (b.saturating_add(1).min(self.dims[2] - 1) - a.saturating_sub(1) + 1) as u64
        };
        let tiles = |axis: usize| -> u64 {
            let n = self.dims[axis];
            let h = self.half_extent[axis];
            let x = c[axis];
            // The extent across the view, in the units tile edges are spaced in: slopes
            // (perspective) or world units (orthographic).
            let range = if self.orthographic { Some((x - r, x + r)) } else { tangent_slopes(x, c.z, r) };
            let Some((lo, hi)) = range else { return n as u64 };
            let tile = |v: f32| ((v / h + 1.0) * 0.5 * n as f32).floor().clamp(-1.0, n as f32) as i64;
            let (a, b) = ((tile(lo) - 1).max(0), (tile(hi) + 1).min(n as i64 - 1));
            (b - a + 1).max(0) as u64
        };
        tiles(0) * tiles(1) * slices(c.z - r, c.z + r)
    }

    /// Whether the sphere contains the whole grid (every corner of its volume), so it touches
    /// every cluster.
    pub fn reaches_every_cluster(&self, center: Vec3, radius: f32) -> bool {
        let c = self.from_world.transform_point3(center);
        let [hx, hy] = self.half_extent;
        let corners = self.depth_range.into_iter().flat_map(|z| {
            let (x, y) = if self.orthographic { (hx, hy) } else { (hx * z, hy * z) };
            [Vec3::new(-x, -y, z), Vec3::new(x, -y, z), Vec3::new(-x, y, z), Vec3::new(x, y, z)]
        });
        corners.into_iter().all(|p| p.distance_squared(c) <= radius * radius)
    }
}

/// The least and greatest slope `s` of the planes `x = s z` through the eye that touch the
/// circle at `(x, z)` of radius `r`: none when the circle holds the eye or reaches behind it
/// (every slope touches it then).
fn tangent_slopes(x: f32, z: f32, r: f32) -> Option<(f32, f32)> {
    let a = z * z - r * r;
    let d = x * x + a;
    if z <= r || a <= 0.0 || d <= 0.0 {
        return None;
    }
    let root = r * d.sqrt();
    Some(((x * z - root) / a, (x * z + root) / a))
}

/// The least and greatest depth of `bounds`' corners in cluster space, if it has finite ones.
fn bounds_depths(from_world: &Mat4, bounds: &Aabb) -> Option<(f32, f32)> {
    if bounds.is_empty() || !bounds.min.is_finite() || !bounds.max.is_finite() {
        return None;
    }
    let corners = (0..8).map(|i| {
        let pick = |bit: u32, lo: f32, hi: f32| if i & bit != 0 { hi } else { lo };
        Vec3::new(
            pick(1, bounds.min.x, bounds.max.x),
            pick(2, bounds.min.y, bounds.max.y),
            pick(4, bounds.min.z, bounds.max.z),
        )
    });
    let depths: Vec<f32> = corners.map(|p| from_world.transform_point3(p).z).collect();
    let lo = depths.iter().copied().fold(f32::MAX, f32::min);
    let hi = depths.iter().copied().fold(f32::MIN, f32::max);
    (lo.is_finite() && hi.is_finite()).then_some((lo, hi))
}

#[cfg(test)]
#[path = "lights_tests.rs"]
mod tests;
