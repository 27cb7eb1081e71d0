//! Shadow views: one per shadow-casting light (a 3 x 2 atlas of cube faces for point lights),
//! the projections its depth passes render with and the constants its shaders read.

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

/// One rendering of a shadow map: the whole map for directional and spot lights, one tile of
/// the six-face atlas for point lights.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadowFace {
    /// Clip-from-world (standard depth 0..1).
    pub clip_from_world: Mat4,
    /// x, y, width, height of the viewport in the map, in texels.
    pub viewport: [u32; 4],
}

/// One light's shadow map for this frame.
#[derive(Clone, Debug, PartialEq)]
pub struct ShadowView {
    /// Index into `FrameScene::lights`.
    pub light: usize,
    /// One face, or six for a point light: its cube unfolded into a 3 x 2 atlas of square
    /// tiles (a 2D map the shaders sample like the others, so no cube-array binding is needed).
    pub faces: Vec<ShadowFace>,
    /// Width and height of the map in texels.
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
    let face = ShadowFace { clip_from_world: proj * view, viewport: [0, 0, resolution, resolution] };
    Some((face, texel, radius, depth))
}

/// The shadow map of `light`: for a directional light fitted to what `camera` (at `aspect`)
/// can see of the scene's draws (`bounds`) and moved in whole texels, so shadow edges keep
/// still while the camera moves; a perspective map for a spot light; six faces for a point
/// light. None when the light has no usable direction or the scene nothing to shadow.
pub fn shadow_view(
    index: usize,
    light: &FrameLight,
    bounds: &Aabb,
    camera: &crate::camera::Camera,
    aspect: f32,
    settings: &RenderSettings,
) -> Option<ShadowView> {
    let resolution = settings.shadow_size.unwrap_or(light.shadow.resolution).clamp(16, 16384);
    let filter = settings.shadow_filter.unwrap_or(light.shadow.filter);
    let size = if light.shadow.source_size.is_finite() { light.shadow.source_size.max(0.0) } else { 0.0 };
    let far = if light.range.is_finite() { light.range.max(0.2) } else { 1e3 };
    let near = (far * 1e-3).max(0.02);
    let mut extra = Vec4::new(1.0, 0.0, near, far);
    let (faces, extent, texel, perspective) = match light.kind {
        LightKind::Directional => {
            let (face, texel, radius, depth) =
                directional_face(light, bounds, camera, aspect, settings, resolution)?;
            // Penumbra in map units per unit of depth: depth span times tan(angular size), over
            // the map's width.
            extra = Vec4::new(1.0, depth * size.to_radians().tan() / (2.0 * radius), 0.0, depth);
            (vec![face], (resolution, resolution), texel, 0.0)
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
            let face = ShadowFace { clip_from_world: proj * view, viewport: [0, 0, resolution, resolution] };
            (vec![face], (resolution, resolution), 2.0 * tan_half / resolution as f32, 1.0)
        }
        LightKind::Point => {
            // Six faces of half the light's resolution each: the atlas is 1.5 x 1 the size of
            // a directional or spot map.
            let face_size = (resolution / 2).max(16);
            let tan_half = face_size as f32 / (face_size - 2 * CUBE_GUARD_TEXELS) as f32;
            let proj = Mat4::perspective_rh(2.0 * tan_half.atan(), 1.0, near, far);
            let faces = (0..CUBE_FACES)
                .map(|f| {
                    let (forward, up) = cube_face_axes(f);
                    let (col, row) = ((f % 3) as u32, (f / 3) as u32);
                    ShadowFace {
                        clip_from_world: proj * Mat4::look_to_rh(light.position, forward, up),
                        viewport: [col * face_size, row * face_size, face_size, face_size],
                    }
                })
                .collect();
            extra = Vec4::new(CUBE_FACES as f32, size / (2.0 * tan_half), near, far);
            (faces, (3 * face_size, 2 * face_size), 2.0 * tan_half / face_size as f32, 1.0)
        }
    };
    let finite = faces.iter().all(|f: &ShadowFace| f.clip_from_world.is_finite()) && extra.is_finite();
    finite.then_some(ShadowView {
        light: index,
        faces,
        extent,
        constant_bias: light.shadow.constant_bias,
        slope_bias: light.shadow.slope_bias,
        cull_front_faces: light.shadow.cull_front_faces,
        params: Vec4::new(texel, light.shadow.normal_offset, perspective, filter_code(filter) as f32),
        filter,
        extra,
    })
}
