//! Shadow views: one per shadow-casting light, the projections its depth passes render with
//! and the constants its shaders read. A directional light's one face fills a map of its own;
//! a spot light's one face and a point light's six cube faces are regions of the frame's
//! shadow atlas ([`super::atlas`]), sized by how much of the screen the light can reach.

use super::atlas::Region;
use crate::camera::Camera;
use crate::frame::FrameLight;
use crate::math::Aabb;
use crate::scene::{LightKind, ShadowFilter};
use crate::settings::RenderSettings;
use glam::{Mat4, Vec3, Vec4};

/// Faces of a point light's shadow map: +X, -X, +Y, -Y, +Z, -Z (the order shadow.glsl picks
/// them by the major axis of the light-to-surface direction).
pub const CUBE_FACES: usize = 6;

/// Texels each cube face renders beyond its 90 degrees, so filter taps near a face's edge stay
/// inside its tile of the atlas (PCF 5x5 and Poisson reach 2.5 texels).
pub const CUBE_GUARD_TEXELS: u32 = 4;

/// One rendering of a shadow map: a directional light's whole map, or one region of the
/// atlas (a spot light's, or one of a point light's cube faces).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadowFace {
    /// Clip-from-world (standard depth 0..1).
    pub clip_from_world: Mat4,
    /// x, y, width, height of the viewport in the map, in texels.
    pub viewport: [u32; 4],
    /// Whether a pass renders it: a cube face with no caster in its sight has none, its region
    /// holds nothing, and the shaders take every point it would cover as lit.
    pub drawn: bool,
}

/// Which image a shadow view renders into.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShadowMap {
    /// The directional light's map of its own.
    Sun,
    /// Regions of the shadow atlas.
    Atlas,
}

/// One light's shadow map for this frame.
#[derive(Clone, Debug, PartialEq)]
pub struct ShadowView {
    /// Index into `FrameScene::lights`.
    pub light: usize,
    /// One face, or six for a point light (+X, -X, +Y, -Y, +Z, -Z: each a square region of the
    /// atlas, so no cube binding is needed).
    pub faces: Vec<ShadowFace>,
    /// The image it renders into.
    pub map: ShadowMap,
    /// Width and height of that image in texels.
    pub extent: (u32, u32),
    /// Constant depth bias (depth units).
    pub constant_bias: f32,
    /// Slope-scaled depth bias.
    pub slope_bias: f32,
    /// Render back faces only.
    pub cull_front_faces: bool,
    /// For the shader: texel world size (or per unit distance), normal offset in texels,
    /// 1 if perspective, and the filter's shader code.
    pub params: Vec4,
    /// The filter the map is sampled with (`params.w` is its code for the shader).
    pub filter: ShadowFilter,
    /// For the shader: faces (1 or 6), PCSS emitter size in map units (per unit of depth for
    /// orthographic maps, per unit distance for perspective ones), near and far distance.
    pub extra: Vec4,
}

impl ShadowView {
    /// Clip-from-world of the first face (the only one of directional and spot maps).
    pub fn clip_from_world(&self) -> Mat4 {
        self.faces[0].clip_from_world
    }
}

/// The filter's code in shaders-glsl/shadow.glsl (and its bit in `COAL_SHADOW_FILTERS`).
pub fn filter_code(filter: ShadowFilter) -> u32 {
    match filter {
        ShadowFilter::Off => 0,
        ShadowFilter::Hardware2x2 => 1,
        ShadowFilter::Pcf3x3 => 2,
        ShadowFilter::Pcf5x5 => 3,
        ShadowFilter::Poisson16 => 4,
        ShadowFilter::Pcss => 5,
    }
}

/// The view direction and an up vector of cube face `face` (see [`CUBE_FACES`]).
pub fn cube_face_axes(face: usize) -> (Vec3, Vec3) {
    match face {
        0 => (Vec3::X, Vec3::Y),
        1 => (Vec3::NEG_X, Vec3::Y),
        2 => (Vec3::Y, Vec3::Z),
        3 => (Vec3::NEG_Y, Vec3::Z),
        4 => (Vec3::Z, Vec3::Y),
        _ => (Vec3::NEG_Z, Vec3::Y),
    }
}

/// The sphere a directional light's map must cover: the part of the scene the camera can see,
/// that is the smaller of the scene's bounding sphere and the sphere around the camera's
/// frustum cut at the farthest scene point or `max_distance`. The second depends only on the camera's near
/// plane, field of view and that distance, not on where it looks, so turning the camera does
/// not resize the map.
fn directional_coverage(
    bounds: &Aabb,
    camera: &crate::camera::Camera,
    aspect: f32,
    max_distance: f32,
) -> (Vec3, f32) {
    let (scene_center, scene_radius) = (bounds.center(), bounds.bounding_radius().max(1e-3));
    // An orthographic view reaches through the whole scene along its axis: all of it may show.
    if camera.orthographic {
        return (scene_center, scene_radius);
    }
    let far = bounds.corners().iter().map(|c| c.distance(camera.eye)).fold(0.0f32, f32::max);
    let near = camera.near.max(1e-3);
    let far = far.min(max_distance).max(near * 2.0);
    let aspect = if aspect.is_finite() && aspect > 0.0 { aspect } else { 1.0 };
    let tan_y = (camera.fov_y.clamp(1e-3, 3.1) * 0.5).tan();
    let half_diagonal = |d: f32| d * tan_y * (1.0 + aspect * aspect).sqrt();
    // Sphere through the far corners centred on the axis: its centre sits where the near and far
    // corners are equally far (clamped to the far plane for wide frusta).
    let (hn, hf) = (half_diagonal(near), half_diagonal(far));
    let c = ((far * far + hf * hf - near * near - hn * hn) / (2.0 * (far - near))).clamp(near, far);
    let slice_radius = ((far - c).powi(2) + hf * hf).sqrt().max((c - near).hypot(hn));
    if slice_radius < scene_radius {
        (camera.eye + camera.forward() * c, slice_radius)
    } else {
        (scene_center, scene_radius)
    }
}

/// The one face of a directional light's orthographic map, fitted to what the camera can see
/// and moved in whole texels, with its texel size, half width and depth span.
fn directional_face(
    light: &FrameLight,
    bounds: &Aabb,
    camera: &crate::camera::Camera,
    aspect: f32,
    settings: &RenderSettings,
    resolution: u32,
) -> Option<(ShadowFace, f32, f32, f32)> {
    if bounds.is_empty() || !bounds.min.is_finite() || !bounds.max.is_finite() {
        return None;
    }
    let dir = light.direction.try_normalize()?;
    let up = if dir.y.abs() > 0.99 { Vec3::Z } else { Vec3::Y };
    let right = dir.cross(up).normalize();
    let up = right.cross(dir);
    let (center, radius) = directional_coverage(bounds, camera, aspect, settings.shadow_distance);
    // The radius in steps of an eighth of its octave: small camera moves keep the texel size,
    // so the grid below stays the same.
    let step = 2f32.powf(radius.log2().floor()) / 8.0;
    let radius = (radius / step).ceil() * step;
    let texel = 2.0 * radius / resolution as f32;
    let snap = |x: f32| (x / texel).round() * texel;
    let (x, y) = (snap(center.dot(right)), snap(center.dot(up)));
    // Depth covers every caster of the scene along the light, not just the visible part.
    let corners = bounds.corners().map(|c| c.dot(dir));
    let (zmin, zmax) = corners.into_iter().fold((f32::MAX, f32::MIN), |(a, b), z| (a.min(z), b.max(z)));
    let margin = (zmax - zmin).max(1e-3) * 0.05;
    let eye = right * x + up * y + dir * (zmin - margin);
    let depth = zmax - zmin + 2.0 * margin;
    let view = Mat4::look_to_rh(eye, dir, up);
    let proj = Mat4::orthographic_rh(-radius, radius, -radius, radius, 0.0, depth);
    let face =
        ShadowFace { clip_from_world: proj * view, viewport: [0, 0, resolution, resolution], drawn: true };
    Some((face, texel, radius, depth))
}

/// How much of the screen's height the light can reach (its sphere's projected size), at least
/// an eighth: a spot or point light's faces get that share of its resolution. 1 for a
/// directional light.
pub fn screen_coverage(light: &FrameLight, camera: &Camera) -> f32 {
    let Some((center, radius)) = super::lights::light_sphere(light) else { return 1.0 };
    let distance = center.distance(camera.eye);
    let share = if camera.orthographic {
        radius / camera.ortho_half_height()
    } else if distance <= radius {
        1.0
    } else {
        radius / (distance * (camera.fov_y.clamp(1e-3, 3.1) * 0.5).tan())
    };
    if share.is_nan() {
        1.0
    } else {
        share.clamp(0.125, 1.0)
    }
}

/// The side of each face `light` asks the atlas (or, directional, its own map) for, powers of
/// two: its resolution (or `shadow_size`), half of it per cube face of a point light, times its
/// [`screen_coverage`] for spot and point lights.
pub fn requested_faces(light: &FrameLight, settings: &RenderSettings, camera: &Camera) -> Vec<u32> {
    let resolution = settings.shadow_size.unwrap_or(light.shadow.resolution).clamp(16, 16384);
    let scaled = |texels: u32| {
        let size = (texels as f32 * screen_coverage(light, camera)).round() as u32;
        size.max(16).next_power_of_two()
    };
    match light.kind {
        LightKind::Directional => vec![resolution.next_power_of_two()],
        LightKind::Spot => vec![scaled(resolution)],
        LightKind::Point => vec![scaled(resolution / 2); CUBE_FACES],
    }
}

/// [`shadow_view`] with the regions the light would ask for alone, each in a map of its own
/// size: for tests and for checking a light has a view at all before the atlas is packed.
pub fn shadow_view_alone(
    index: usize,
    light: &FrameLight,
    bounds: &Aabb,
    camera: &Camera,
    aspect: f32,
    settings: &RenderSettings,
) -> Option<ShadowView> {
    let faces = requested_faces(light, settings, camera);
    let size = faces[0];
    let regions: Vec<Region> = (0..faces.len() as u32).map(|f| Region { x: f * size, y: 0, size }).collect();
    shadow_view(index, light, bounds, camera, aspect, settings, (&regions, (size * faces.len() as u32, size)))
}

/// The shadow view of `light` rendering into `regions` (one per face) of a map of `extent`
/// texels: for a directional light fitted to what `camera` (at `aspect`) can see of the scene's
/// draws (`bounds`) and moved in whole texels, so shadow edges keep still while the camera
/// moves; a perspective view for a spot light; six faces for a point light. None when the light
/// has no usable direction or the scene nothing to shadow.
pub fn shadow_view(
    index: usize,
    light: &FrameLight,
    bounds: &Aabb,
    camera: &Camera,
    aspect: f32,
    settings: &RenderSettings,
    (regions, extent): (&[Region], (u32, u32)),
) -> Option<ShadowView> {
    let region = *regions.first()?;
    let resolution = region.size;
    let viewport = |r: &Region| [r.x, r.y, r.size, r.size];
    let filter = settings.shadow_filter.unwrap_or(light.shadow.filter);
    let size = if light.shadow.source_size.is_finite() { light.shadow.source_size.max(0.0) } else { 0.0 };
    let far = if light.range.is_finite() { light.range.max(0.2) } else { 1e3 };
    let near = (far * 1e-3).max(0.02);
    let mut extra = Vec4::new(1.0, 0.0, near, far);
    let (faces, texel, perspective) = match light.kind {
        LightKind::Directional => {
            let (mut face, texel, radius, depth) =
                directional_face(light, bounds, camera, aspect, settings, resolution)?;
            face.viewport = viewport(&region);
            // Penumbra in map units per unit of depth: depth span times tan(angular size), over
            // the map's width.
            extra = Vec4::new(1.0, depth * size.to_radians().tan() / (2.0 * radius), 0.0, depth);
            (vec![face], texel, 0.0)
        }
        LightKind::Spot => {
            let dir = light.direction.try_normalize()?;
            let up = if dir.y.abs() > 0.99 { Vec3::Z } else { Vec3::Y };
            let half = light.cos_outer.clamp(-1.0, 1.0).acos();
            // A little wider than the cone, so PCF taps at the rim stay inside the map.
            let fov = (2.0 * half * 1.05).clamp(0.05, 3.0);
            let view = Mat4::look_to_rh(light.position, dir, up);
            let proj = Mat4::perspective_rh(fov, 1.0, near, far);
            let tan_half = (fov * 0.5).tan();
            extra.y = size / (2.0 * tan_half);
            let face = ShadowFace { clip_from_world: proj * view, viewport: viewport(&region), drawn: true };
            (vec![face], 2.0 * tan_half / resolution as f32, 1.0)
        }
        LightKind::Point => {
            if regions.len() < CUBE_FACES {
                return None;
            }
            // Each face renders a little past its 90 degrees (the guard texels), so filter taps
            // at its edge stay inside its region.
            let tan_half = resolution as f32 / (resolution - 2 * CUBE_GUARD_TEXELS).max(1) as f32;
            let proj = Mat4::perspective_rh(2.0 * tan_half.atan(), 1.0, near, far);
            let faces = (0..CUBE_FACES)
                .map(|f| {
                    let (forward, up) = cube_face_axes(f);
                    ShadowFace {
                        clip_from_world: proj * Mat4::look_to_rh(light.position, forward, up),
                        viewport: viewport(&regions[f]),
                        drawn: true,
                    }
                })
                .collect();
            extra = Vec4::new(CUBE_FACES as f32, size / (2.0 * tan_half), near, far);
            (faces, 2.0 * tan_half / resolution as f32, 1.0)
        }
    };
    let finite = faces.iter().all(|f: &ShadowFace| f.clip_from_world.is_finite()) && extra.is_finite();
    let map = if light.kind == LightKind::Directional { ShadowMap::Sun } else { ShadowMap::Atlas };
    finite.then_some(ShadowView {
        light: index,
        faces,
        map,
        extent,
        constant_bias: light.shadow.constant_bias,
        slope_bias: light.shadow.slope_bias,
        cull_front_faces: light.shadow.cull_front_faces,
        params: Vec4::new(texel, light.shadow.normal_offset, perspective, filter_code(filter) as f32),
        filter,
        extra,
    })
}
