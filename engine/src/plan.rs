//! Frame planning: from a [`FrameScene`] and the [`RenderSettings`], the render graph of the
//! passes this scene calls for, and one display list per pass, built in parallel.
//!
//! Passes exist only when needed: a light gets a shadow pass only if it casts shadows, shadows
//! are on, and some caster lies inside its frustum; bloom only when it has a visible effect;
//! the output pass is a readback for headless frames and a present for windows.

use crate::display_list::{DisplayList, PipelineKey};
use crate::frame::{FrameLight, FrameScene};
use crate::frustum::Frustum;
use crate::graph::{
    Access, ClearValue, CompiledGraph, Format, GraphError, Handle, Image, ImageDesc, PassKind, RenderGraph,
};
use crate::math::Aabb;
use crate::profile::Profiler;
use crate::scene::{LightKind, ShadowFilter};
use crate::settings::{RenderPath, RenderSettings};
#[cfg(test)]
use glam::Vec2;
use glam::{Mat4, Vec3, Vec4};
use rayon::prelude::*;

/// Shadow maps a frame can have: the forward shader binds this many (lavapipe cannot index
/// sampler arrays dynamically, so each is its own binding).
pub const MAX_SHADOW_MAPS: usize = 4;

/// Where the frame's final image goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutputKind {
    /// Copied back to the CPU (headless rendering).
    Readback,
    /// Presented to a window.
    Present,
    /// Sampled by the editor's UI pass (the viewport panel's image).
    Ui,
}

/// The frame's output image.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct OutputDesc {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Its format.
    pub format: Format,
    /// Readback or present.
    pub kind: OutputKind,
}

/// Faces of a point light's shadow map: +X, -X, +Y, -Y, +Z, -Z (the order shadow.glsl picks
/// them by the major axis of the light-to-surface direction).
pub const CUBE_FACES: usize = 6;

/// The main depth buffer's far plane: reversed Z puts it at 0.
const FAR_DEPTH: ClearValue = ClearValue::Depth(0.0);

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
    /// 1 if perspective, filter.
    pub params: Vec4,
    /// For the shader: faces (1 or 6), PCSS emitter size in map units (per unit of depth for
    /// orthographic maps, per unit distance for perspective ones), near and far distance.
    pub extra: Vec4,
}

impl FramePlan {
    /// The shadow filters the frame's maps use, bit n for filter code n (`COAL_SHADOW_FILTERS`
    /// in shaders-glsl/shadow.glsl); 0 when the frame has no shadow map.
    pub fn shadow_filters(&self) -> u32 {
        self.shadow_views.iter().fold(0, |mask, v| mask | 1 << (v.params.w.round() as u32).min(31))
    }
}

impl ShadowView {
    /// Clip-from-world of the first face (the only one of directional and spot maps).
    pub fn clip_from_world(&self) -> Mat4 {
        self.faces[0].clip_from_world
    }
}

/// A frame ready to record: the compiled graph, a display list per kept pass (same order), and
/// the shadow views the shadow passes render.
#[derive(Clone, Debug)]
pub struct FramePlan {
    /// Kept passes in order, their resources and barriers.
    pub graph: CompiledGraph,
    /// `lists[i]` belongs to `graph.passes[i]`.
    pub lists: Vec<DisplayList>,
    /// Shadow views, `shadow_views[k]` is shadow map k of the forward shader.
    pub shadow_views: Vec<ShadowView>,
    /// The graph image of each shadow map, like `shadow_views`.
    pub shadow_maps: Vec<crate::graph::ResourceId>,
    /// The settings the plan was made with.
    pub settings: RenderSettings,
}

/// The filter's code in shaders-glsl/shadow.glsl.
fn filter_code(filter: ShadowFilter) -> f32 {
    match filter {
        ShadowFilter::Off => 0.0,
        ShadowFilter::Hardware2x2 => 1.0,
        ShadowFilter::Pcf3x3 => 2.0,
        ShadowFilter::Pcf5x5 => 3.0,
        ShadowFilter::Poisson16 => 4.0,
        ShadowFilter::Pcss => 5.0,
    }
}

/// The view direction and an up vector of cube face `face` (see [`CUBE_FACES`]).
fn cube_face_axes(face: usize) -> (Vec3, Vec3) {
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
            if bounds.is_empty() || !bounds.min.is_finite() || !bounds.max.is_finite() {
                return None;
            }
            let dir = light.direction.try_normalize()?;
            let up = if dir.y.abs() > 0.99 { Vec3::Z } else { Vec3::Y };
            let right = dir.cross(up).normalize();
            let up = right.cross(dir);
            let (center, radius) = directional_coverage(bounds, camera, aspect, settings.shadow_distance);
            // The radius in steps of an eighth of its octave: small camera moves keep the
            // texel size, so the grid below stays the same.
            let step = 2f32.powf(radius.log2().floor()) / 8.0;
            let radius = (radius / step).ceil() * step;
            let texel = 2.0 * radius / resolution as f32;
            let snap = |x: f32| (x / texel).round() * texel;
            let (x, y) = (snap(center.dot(right)), snap(center.dot(up)));
            // Depth covers every caster of the scene along the light, not just the visible part.
            let corners = bounds.corners().map(|c| c.dot(dir));
            let (zmin, zmax) =
                corners.into_iter().fold((f32::MAX, f32::MIN), |(a, b), z| (a.min(z), b.max(z)));
            let margin = (zmax - zmin).max(1e-3) * 0.05;
            let eye = right * x + up * y + dir * (zmin - margin);
            let depth = zmax - zmin + 2.0 * margin;
            let view = Mat4::look_to_rh(eye, dir, up);
            let proj = Mat4::orthographic_rh(-radius, radius, -radius, radius, 0.0, depth);
            // Penumbra in map units per unit of depth: depth span times tan(angular size), over
            // the map's width.
            extra = Vec4::new(1.0, depth * size.to_radians().tan() / (2.0 * radius), 0.0, depth);
            let face = ShadowFace { clip_from_world: proj * view, viewport: [0, 0, resolution, resolution] };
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
        params: Vec4::new(texel, light.shadow.normal_offset, perspective, filter_code(filter)),
        extra,
    })
}

/// A pass about to be declared: its display list is built later, in parallel.
enum ListSpec {
    Geometry {
        pipeline: PipelineKey,
        clip: Mat4,
        materials: bool,
        casters_only: bool,
        /// Leave transparent draws to the transparent pass.
        opaque_only: bool,
    },
    /// The transparent draws, back to front from the camera.
    Transparent {
        clip: Mat4,
    },
    Fullscreen(PipelineKey),
    /// A post step with its parameters.
    Post([f32; 4]),
    None,
}

/// Plans `frame`: declares the passes the scene calls for, compiles (culling what nothing needs),
/// and builds the kept passes' display lists in parallel.
pub fn plan_frame(
    frame: &FrameScene,
    settings: &RenderSettings,
    output: OutputDesc,
) -> Result<FramePlan, GraphError> {
    plan_frame_profiled(frame, settings, output, &Profiler::new())
}

/// [`plan_frame`], with a span for building the graph and one per display list in `profiler`.
pub fn plan_frame_profiled(
    frame: &FrameScene,
    settings: &RenderSettings,
    output: OutputDesc,
    profiler: &Profiler,
) -> Result<FramePlan, GraphError> {
    let graph_span = profiler.span("plan graph");
    let aspect = output.width as f32 / output.height.max(1) as f32;
    let camera_clip = frame.camera.view_projection(aspect);
    let bounds = frame.bounds();
    let mut graph = RenderGraph::new();
    let mut specs: Vec<(String, ListSpec)> = Vec::new();

    // Shadow maps: one per shadow-casting light that sees a caster, up to MAX_SHADOW_MAPS; a
    // pass per face, and only faces that see a caster (the map is cleared to "lit" anyway).
    let mut shadow_views = Vec::new();
    let mut shadow_maps: Vec<Handle<Image>> = Vec::new();
    if settings.shadows {
        for (i, light) in frame.lights.iter().enumerate().filter(|(_, l)| l.casts_shadows) {
            if shadow_views.len() == MAX_SHADOW_MAPS {
                tracing::warn!("more than {MAX_SHADOW_MAPS} shadow-casting lights; light {i} casts none");
                break;
            }
            let Some(view) = shadow_view(i, light, &bounds, &frame.camera, aspect, settings) else {
                continue;
            };
            let sees_caster = |face: &ShadowFace| {
                let frustum = Frustum::from_clip(&face.clip_from_world);
                frame.draws.iter().any(|d| d.casts_shadows && frustum.intersects(&d.world_aabb))
            };
            let faces: Vec<usize> = (0..view.faces.len())
                .filter(|&f| settings.force_passes || sees_caster(&view.faces[f]))
                .collect();
            if faces.is_empty() {
                continue;
            }
            let k = shadow_views.len();
            let mut map = graph.create_image(ImageDesc::fixed(
                format!("shadow map {k}"),
                view.extent.0,
                view.extent.1,
                Format::Depth32Float,
            ));
            for face in faces {
                let name = if view.faces.len() == 1 {
                    format!("shadow {k}")
                } else {
                    format!("shadow {k} {}", ["+x", "-x", "+y", "-y", "+z", "-z"][face])
                };
                graph
                    .add_pass(name.clone(), PassKind::Shadow { light: i, face: face as u32 })
                    // Standard Z: 1 is the far plane, "lit" for faces no caster reaches.
                    .write_clear(&mut map, Access::DepthAttachment, ClearValue::Depth(1.0));
                specs.push((
                    name,
                    ListSpec::Geometry {
                        pipeline: PipelineKey::ShadowDepth,
                        clip: view.faces[face].clip_from_world,
                        materials: false,
                        casters_only: true,
                        opaque_only: false,
                    },
                ));
            }
            shadow_maps.push(map);
            shadow_views.push(view);
        }
    }

    let background = ClearValue::Color(frame.background.extend(1.0).to_array());
    let mut hdr = graph.create_image(ImageDesc::hdr("hdr colour"));
    let mut depth = graph.create_image(ImageDesc::depth("depth"));
    match settings.path {
        RenderPath::Forward => {
            let mut pass = graph.add_pass("forward", PassKind::Forward);
            for map in &shadow_maps {
                pass.read(map, Access::DepthSampled);
            }
            pass.write_clear(&mut hdr, Access::ColorAttachment, background).write_clear(
                &mut depth,
                Access::DepthAttachment,
                FAR_DEPTH,
            );
            specs.push((
                "forward".into(),
                ListSpec::Geometry {
                    pipeline: PipelineKey::Forward,
                    clip: camera_clip,
                    materials: true,
                    casters_only: false,
                    opaque_only: true,
                },
            ));
        }
        RenderPath::Deferred => {
            let mut albedo = graph.create_image(ImageDesc::output("gbuffer albedo", Format::Rgba8Srgb));
            let mut normal = graph.create_image(ImageDesc::output("gbuffer normal", Format::Rgba16Float));
            graph
                .add_pass("gbuffer", PassKind::GBuffer)
                .write_clear(&mut albedo, Access::ColorAttachment, background)
                .write_clear(&mut normal, Access::ColorAttachment, background)
                .write_clear(&mut depth, Access::DepthAttachment, FAR_DEPTH);
            specs.push((
                "gbuffer".into(),
                ListSpec::Geometry {
                    pipeline: PipelineKey::Forward,
                    clip: camera_clip,
                    materials: true,
                    casters_only: false,
                    opaque_only: true,
                },
            ));
            let mut pass = graph.add_pass("lighting", PassKind::Lighting);
            pass.read(&albedo, Access::Sampled).read(&normal, Access::Sampled).read(&depth, Access::Sampled);
            for map in &shadow_maps {
                pass.read(map, Access::DepthSampled);
            }
            pass.write(&mut hdr, Access::ColorAttachment);
            specs.push(("lighting".into(), ListSpec::Fullscreen(PipelineKey::Forward)));
        }
    }

    // The sky fills what no surface covered (depth still at the far plane), over the lit image.
    if settings.sky_pass(frame.skybox) {
        graph
            .add_pass("sky", PassKind::Skybox)
            .read(&depth, Access::Sampled)
            .write(&mut hdr, Access::ColorAttachment);
        specs.push(("sky".into(), ListSpec::Fullscreen(PipelineKey::Forward)));
    }

    // Transparent draws blend over the opaque image and the sky, back to front, lit like the
    // forward pass; they test the opaque depth but do not write it.
    let camera_frustum = Frustum::from_clip(&camera_clip);
    if frame.draws.iter().any(|d| d.transparent && camera_frustum.intersects(&d.world_aabb)) {
        let mut pass = graph.add_pass("transparent", PassKind::Transparent);
        for map in &shadow_maps {
            pass.read(map, Access::DepthSampled);
        }
        pass.write(&mut hdr, Access::ColorAttachment).write(&mut depth, Access::DepthAttachment);
        specs.push(("transparent".into(), ListSpec::Transparent { clip: camera_clip }));
    }

    // Bloom: bright pass at half size, a down chain, then an up chain that adds each level back.
    let mut bloom = None;
    // Forced, zero-strength bloom still runs the chain (what `coal bench frame` compares).
    if settings.bloom_active() || (settings.force_passes && settings.bloom && settings.bloom_levels > 0) {
        let levels = settings.bloom_levels;
        let mut down = Vec::with_capacity(levels as usize);
        let mut bright = graph.create_image(ImageDesc::hdr("bloom 0").scaled(1, 2));
        graph
            .add_pass("bloom bright", PassKind::BloomBright)
            .read(&hdr, Access::Sampled)
            .write(&mut bright, Access::ColorAttachment);
        specs.push(("bloom bright".into(), ListSpec::Fullscreen(PipelineKey::Forward)));
        down.push(bright);
        for level in 1..levels {
            let mut next = graph.create_image(ImageDesc::hdr(format!("bloom {level}")).scaled(1, 2 << level));
            let name = format!("bloom down {level}");
            graph
                .add_pass(name.clone(), PassKind::BloomDown { level })
                .read(&down[level as usize - 1], Access::Sampled)
                .write(&mut next, Access::ColorAttachment);
            specs.push((name, ListSpec::Fullscreen(PipelineKey::Forward)));
            down.push(next);
        }
        let mut up = down.pop().expect("at least one bloom level");
        for level in (0..levels - 1).rev() {
            let mut sum =
                graph.create_image(ImageDesc::hdr(format!("bloom up {level}")).scaled(1, 2 << level));
            let name = format!("bloom up {level}");
            graph
                .add_pass(name.clone(), PassKind::BloomUp { level })
                .read(&up, Access::Sampled)
                .read(&down[level as usize], Access::Sampled)
                .write(&mut sum, Access::ColorAttachment);
            specs.push((name, ListSpec::Fullscreen(PipelineKey::Forward)));
            up = sum;
        }
        bloom = Some(up);
    }

    // Blur (two separable passes) and grayscale work on the HDR image, before tonemapping.
    if settings.blur > 0.0 {
        for (name, dir) in [("blur horizontal", [1.0, 0.0]), ("blur vertical", [0.0, 1.0])] {
            let mut blurred = graph.create_image(ImageDesc::hdr(name));
            graph
                .add_pass(name, PassKind::Blur)
                .read(&hdr, Access::Sampled)
                .write(&mut blurred, Access::ColorAttachment);
            specs.push((name.into(), ListSpec::Post([dir[0], dir[1], settings.blur, 0.0])));
            hdr = blurred;
        }
    }
    if settings.grayscale {
        let mut grey = graph.create_image(ImageDesc::hdr("grayscale"));
        graph
            .add_pass("grayscale", PassKind::Grayscale)
            .read(&hdr, Access::Sampled)
            .write(&mut grey, Access::ColorAttachment);
        specs.push(("grayscale".into(), ListSpec::Post([0.0; 4])));
        hdr = grey;
    }

    let initial = match output.kind {
        OutputKind::Readback => Access::HostRead,
        OutputKind::Present => Access::Present,
        OutputKind::Ui => Access::Sampled,
    };
    let mut out = graph.import_image(ImageDesc::output("output", output.format), initial);
    let mut tonemap = graph.add_pass("tonemap", PassKind::Tonemap);
    tonemap.read(&hdr, Access::Sampled);
    if let Some(bloom) = &bloom {
        tonemap.read(bloom, Access::Sampled);
    }
    tonemap.write(&mut out, Access::ColorAttachment);
    specs.push(("tonemap".into(), ListSpec::Fullscreen(PipelineKey::Forward)));
    match output.kind {
        OutputKind::Readback => {
            graph.add_pass("readback", PassKind::Readback).read(&out, Access::TransferSrc).side_effect();
            specs.push(("readback".into(), ListSpec::None));
        }
        OutputKind::Present => {
            graph.add_pass("present", PassKind::Present).read(&out, Access::Present).side_effect();
            specs.push(("present".into(), ListSpec::None));
        }
        // The editor records its UI pass itself, after this frame's submission on the same
        // queue; the graph declares it so the output ends ready for sampling.
        OutputKind::Ui => {
            graph.add_pass("ui", PassKind::Ui).read(&out, Access::Sampled).side_effect();
            specs.push(("ui".into(), ListSpec::None));
        }
    }

    let compiled = graph.compile()?;
    drop(graph_span);
    // Display lists of the kept passes, built in parallel (the shadow and camera lists are the
    // ones with real work: culling and sorting every draw).
    let lists = compiled
        .passes
        .par_iter()
        .map(|pass| {
            let _span = profiler.span_with("display-list build", &[("pass", &pass.name)]);
            let spec = specs.iter().find(|(name, _)| *name == pass.name).map(|(_, s)| s);
            match spec {
                Some(&ListSpec::Geometry { pipeline, clip, materials, casters_only, opaque_only }) => {
                    DisplayList::geometry(
                        pass.name.clone(),
                        pipeline,
                        frame,
                        &Frustum::from_clip(&clip),
                        materials,
                        |d| (!casters_only || d.casts_shadows) && (!opaque_only || !d.transparent),
                    )
                }
                Some(&ListSpec::Transparent { clip }) => DisplayList::back_to_front(
                    pass.name.clone(),
                    PipelineKey::Forward,
                    frame,
                    &Frustum::from_clip(&clip),
                    frame.camera.eye,
                    |d| d.transparent,
                ),
                Some(&ListSpec::Fullscreen(pipeline)) => DisplayList::fullscreen(pass.name.clone(), pipeline),
                Some(&ListSpec::Post(params)) => {
                    DisplayList { params, ..DisplayList::fullscreen(pass.name.clone(), PipelineKey::Forward) }
                }
                _ => DisplayList { pass: pass.name.clone(), ..DisplayList::default() },
            }
        })
        .collect();
    let shadow_maps = shadow_maps.iter().map(|m| m.id()).collect();
    Ok(FramePlan { graph: compiled, lists, shadow_views, shadow_maps, settings: settings.clone() })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Camera;
    use crate::frame::{DrawItem, MaterialId, MeshId};

    fn draw(at: Vec3, casts: bool) -> DrawItem {
        DrawItem {
            mesh: MeshId(0),
            material: MaterialId(0),
            world: Mat4::from_translation(at),
            world_aabb: Aabb::new(at - Vec3::splat(0.5), at + Vec3::splat(0.5)),
            casts_shadows: casts,
            receives_shadows: true,
            transparent: false,
            entity: None,
        }
    }

    fn sun(casts: bool) -> FrameLight {
        FrameLight {
            casts_shadows: casts,
            ..FrameLight::directional(Vec3::new(0.3, -1.0, 0.2), Vec3::ONE, 2.0)
        }
    }

    fn spot_at(position: Vec3, direction: Vec3) -> FrameLight {
        FrameLight {
            kind: LightKind::Spot,
            position,
            direction: direction.normalize(),
            range: 10.0,
            cos_inner: 0.3f32.cos(),
            cos_outer: 0.4f32.cos(),
            casts_shadows: true,
            ..FrameLight::directional(Vec3::NEG_Y, Vec3::ONE, 5.0)
        }
    }

    fn scene(lights: Vec<FrameLight>, draws: Vec<DrawItem>) -> FrameScene {
        FrameScene {
            camera: Camera {
                eye: Vec3::new(0.0, 2.0, 8.0),
                target: Vec3::ZERO,
                up: Vec3::Y,
                fov_y: 0.8,
                near: 0.1,
            },
            lights,
            sky_ambient: Vec3::splat(0.1),
            ground_ambient: Vec3::splat(0.05),
            background: Vec3::ZERO,
            skybox: false,
            draws,
        }
    }

    const HEADLESS: OutputDesc =
        OutputDesc { width: 256, height: 256, format: Format::Rgba8Srgb, kind: OutputKind::Readback };

    fn passes(frame: &FrameScene, settings: &[&str], output: OutputDesc) -> Vec<String> {
        let settings = RenderSettings::from_assignments(settings).unwrap();
        plan_frame(frame, &settings, output)
            .unwrap()
            .graph
            .pass_names()
            .into_iter()
            .map(String::from)
            .collect()
    }

    #[test]
    fn shadowed_scene_with_bloom_has_every_pass_in_order() {
        let frame = scene(vec![sun(true)], vec![draw(Vec3::ZERO, true), draw(Vec3::X * 2.0, true)]);
        assert_eq!(
            passes(&frame, &["bloom_levels=3"], HEADLESS),
            [
                "shadow 0",
                "forward",
                "bloom bright",
                "bloom down 1",
                "bloom down 2",
                "bloom up 1",
                "bloom up 0",
                "tonemap",
                "readback"
            ]
        );
    }

    #[test]
    fn shadows_off_means_no_shadow_pass() {
        let frame = scene(vec![sun(true)], vec![draw(Vec3::ZERO, true)]);
        assert_eq!(
            passes(&frame, &["shadows=off", "bloom=off"], HEADLESS),
            ["forward", "tonemap", "readback"]
        );
    }

    #[test]
    fn light_that_casts_no_shadows_gets_no_shadow_pass() {
        let frame =
            scene(vec![sun(false), spot_at(Vec3::Y * 4.0, Vec3::NEG_Y)], vec![draw(Vec3::ZERO, true)]);
        let mut spot_off = frame.clone();
        spot_off.lights[1].casts_shadows = false;
        assert_eq!(passes(&spot_off, &["bloom=off"], HEADLESS), ["forward", "tonemap", "readback"]);
        assert_eq!(passes(&frame, &["bloom=off"], HEADLESS), ["shadow 0", "forward", "tonemap", "readback"]);
    }

    #[test]
    fn spot_light_without_casters_in_its_cone_has_no_shadow_pass() {
        // Aimed away from the only object, and the object casts anyway.
        let away = scene(vec![spot_at(Vec3::Y * 4.0, Vec3::Y)], vec![draw(Vec3::ZERO, true)]);
        assert_eq!(passes(&away, &["bloom=off"], HEADLESS), ["forward", "tonemap", "readback"]);
        // Aimed at an object that does not cast.
        let non_caster = scene(vec![spot_at(Vec3::Y * 4.0, Vec3::NEG_Y)], vec![draw(Vec3::ZERO, false)]);
        assert_eq!(passes(&non_caster, &["bloom=off"], HEADLESS), ["forward", "tonemap", "readback"]);
    }

    #[test]
    fn bloom_off_or_zero_strength_has_no_bloom_pass() {
        let frame = scene(vec![sun(false)], vec![draw(Vec3::ZERO, true)]);
        assert_eq!(passes(&frame, &["bloom=off"], HEADLESS), ["forward", "tonemap", "readback"]);
        assert_eq!(passes(&frame, &["bloom_intensity=0"], HEADLESS), ["forward", "tonemap", "readback"]);
    }

    #[test]
    fn blur_and_grayscale_exist_only_when_asked_for() {
        let frame = scene(vec![sun(false)], vec![draw(Vec3::ZERO, true)]);
        assert_eq!(passes(&frame, &["bloom=off"], HEADLESS), ["forward", "tonemap", "readback"]);
        assert_eq!(
            passes(&frame, &["bloom=off", "blur=2", "grayscale=on"], HEADLESS),
            ["forward", "blur horizontal", "blur vertical", "grayscale", "tonemap", "readback"]
        );
    }

    #[test]
    fn sky_pass_exists_only_when_on_and_draws_over_the_lit_image() {
        let frame = scene(vec![sun(false)], vec![draw(Vec3::ZERO, true)]);
        assert_eq!(passes(&frame, &["bloom=off"], HEADLESS), ["forward", "tonemap", "readback"]);
        assert_eq!(
            passes(&frame, &["bloom=off", "sky=on"], HEADLESS),
            ["forward", "sky", "tonemap", "readback"]
        );
        assert_eq!(
            passes(&frame, &["bloom=off", "sky=on", "path=deferred"], HEADLESS),
            ["gbuffer", "lighting", "sky", "tonemap", "readback"]
        );
    }

    #[test]
    fn window_output_presents_instead_of_reading_back() {
        let frame = scene(vec![sun(false)], vec![draw(Vec3::ZERO, true)]);
        let window = OutputDesc { format: Format::Bgra8Srgb, kind: OutputKind::Present, ..HEADLESS };
        assert_eq!(passes(&frame, &["bloom=off"], window), ["forward", "tonemap", "present"]);
    }

    #[test]
    fn editor_viewport_output_ends_in_the_ui_pass_that_samples_it() {
        let frame = scene(vec![sun(false)], vec![draw(Vec3::ZERO, true)]);
        let viewport = OutputDesc { kind: OutputKind::Ui, ..HEADLESS };
        assert_eq!(passes(&frame, &["bloom=off"], viewport), ["forward", "tonemap", "ui"]);
        let plan = plan_frame(&frame, &RenderSettings::default(), viewport).unwrap();
        let ui = plan.graph.passes.last().unwrap();
        assert_eq!(ui.kind, PassKind::Ui);
        assert_eq!(ui.reads.len(), 1);
        assert_eq!(ui.reads[0].1, Access::Sampled);
    }

    #[test]
    fn deferred_path_has_gbuffer_and_lighting_instead_of_forward() {
        let frame = scene(vec![sun(true)], vec![draw(Vec3::ZERO, true)]);
        assert_eq!(
            passes(&frame, &["path=deferred", "bloom=off"], HEADLESS),
            ["shadow 0", "gbuffer", "lighting", "tonemap", "readback"]
        );
    }

    #[test]
    fn at_most_four_shadow_maps() {
        let lights = (0..6).map(|_| sun(true)).collect();
        let frame = scene(lights, vec![draw(Vec3::ZERO, true)]);
        let plan = plan_frame(&frame, &RenderSettings::default(), HEADLESS).unwrap();
        assert_eq!(plan.shadow_views.len(), MAX_SHADOW_MAPS);
    }

    #[test]
    fn display_lists_match_their_passes_and_cull_per_frustum() {
        // One object far outside the camera's view, behind it.
        let frame =
            scene(vec![sun(true)], vec![draw(Vec3::ZERO, true), draw(Vec3::new(0.0, 0.0, 30.0), true)]);
        let plan =
            plan_frame(&frame, &RenderSettings::from_assignments(&["bloom=off"]).unwrap(), HEADLESS).unwrap();
        assert_eq!(plan.lists.len(), plan.graph.passes.len());
        for (list, pass) in plan.lists.iter().zip(&plan.graph.passes) {
            assert_eq!(list.pass, pass.name);
        }
        // The sun's map covers what the camera sees: the object behind it casts nowhere visible.
        assert_eq!((plan.lists[0].draws, plan.lists[0].culled), (1, 1), "the sun's map fits the view");
        assert_eq!((plan.lists[1].draws, plan.lists[1].culled), (1, 1), "the camera culls the far object");
    }

    #[test]
    fn shadow_views_are_finite_for_lights_looking_straight_down() {
        let down = FrameLight { casts_shadows: true, ..FrameLight::directional(Vec3::NEG_Y, Vec3::ONE, 1.0) };
        let bounds = Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0));
        let camera = scene(vec![], vec![]).camera;
        let settings = RenderSettings::default();
        let view = shadow_view(0, &down, &bounds, &camera, 1.0, &settings).unwrap();
        assert!(view.clip_from_world().is_finite());
        let spot = spot_at(Vec3::Y * 3.0, Vec3::NEG_Y);
        assert!(shadow_view(0, &spot, &bounds, &camera, 1.0, &settings)
            .unwrap()
            .clip_from_world()
            .is_finite());
    }

    fn point_at(position: Vec3) -> FrameLight {
        FrameLight { kind: LightKind::Point, position, range: 10.0, ..spot_at(position, Vec3::NEG_Y) }
    }

    #[test]
    fn point_light_renders_only_the_cube_faces_that_see_a_caster() {
        // The caster lies below the light: only the -Y face sees it.
        let frame = scene(vec![point_at(Vec3::Y * 3.0)], vec![draw(Vec3::ZERO, true)]);
        assert_eq!(
            passes(&frame, &["bloom=off"], HEADLESS),
            ["shadow 0 -y", "forward", "tonemap", "readback"]
        );
        // Casters all around: six faces, one map of 3 x 2 tiles.
        let around = [Vec3::X, Vec3::NEG_X, Vec3::Y, Vec3::NEG_Y, Vec3::Z, Vec3::NEG_Z]
            .map(|d| draw(d * 3.0, true))
            .to_vec();
        let frame = scene(vec![point_at(Vec3::ZERO)], around);
        let plan =
            plan_frame(&frame, &RenderSettings::from_assignments(&["bloom=off"]).unwrap(), HEADLESS).unwrap();
        let shadow_passes: Vec<_> =
            plan.graph.passes.iter().filter(|p| matches!(p.kind, PassKind::Shadow { .. })).collect();
        assert_eq!(shadow_passes.len(), 6);
        let view = &plan.shadow_views[0];
        assert_eq!(view.faces.len(), 6);
        assert_eq!(view.extent, (3 * 1024, 2 * 1024), "faces of half the default 2048 texels");
        // Each face's lists hold exactly the caster on its axis.
        for (list, pass) in plan.lists.iter().zip(&plan.graph.passes).take(6) {
            assert_eq!(list.draws, 1, "{}", pass.name);
        }
        // A point on each axis projects inside its own face's frustum, and the tiles tile the map.
        for (f, face) in view.faces.iter().enumerate() {
            let (forward, _) = cube_face_axes(f);
            let clip = face.clip_from_world * (forward * 2.0).extend(1.0);
            let ndc = clip.truncate() / clip.w;
            assert!(ndc.x.abs() < 1e-4 && ndc.y.abs() < 1e-4 && (0.0..1.0).contains(&ndc.z), "face {f}");
            let [x, y, w, h] = face.viewport;
            assert_eq!((x, y, w, h), ((f as u32 % 3) * 1024, (f as u32 / 3) * 1024, 1024, 1024));
        }
    }

    #[test]
    fn transparent_draws_get_their_own_pass_after_the_sky_back_to_front() {
        let mut near = draw(Vec3::new(0.0, 0.0, 4.0), true);
        near.transparent = true;
        let mut far = draw(Vec3::new(0.0, 0.0, -4.0), true);
        far.transparent = true;
        let frame = scene(vec![sun(false)], vec![draw(Vec3::ZERO, true), near, far]);
        let settings = RenderSettings::from_assignments(&["bloom=off", "sky=on"]).unwrap();
        let plan = plan_frame(&frame, &settings, HEADLESS).unwrap();
        assert_eq!(plan.graph.pass_names(), ["forward", "sky", "transparent", "tonemap", "readback"]);
        assert_eq!(plan.lists[0].draws, 1, "the forward pass draws only the opaque object");
        let order: Vec<u32> = plan.lists[2]
            .commands
            .iter()
            .filter_map(|c| match c {
                crate::display_list::DrawCommand::DrawMesh { draw } => Some(*draw),
                _ => None,
            })
            .collect();
        assert_eq!(order, [2, 1], "the farther draw first");
        // Deferred: the G-buffer leaves them out too; an opaque scene has no transparent pass.
        let deferred = RenderSettings { path: RenderPath::Deferred, ..settings.clone() };
        let plan = plan_frame(&frame, &deferred, HEADLESS).unwrap();
        assert_eq!(plan.lists[0].draws, 1);
        assert!(plan.graph.pass_names().contains(&"transparent"));
        let opaque = scene(vec![sun(false)], vec![draw(Vec3::ZERO, true)]);
        assert!(!passes(&opaque, &["bloom=off"], HEADLESS).contains(&"transparent".to_string()));
    }

    #[test]
    fn the_shadow_filter_mask_names_the_filters_the_frame_uses() {
        let frame = scene(vec![sun(true), spot_at(Vec3::Y * 4.0, Vec3::NEG_Y)], vec![draw(Vec3::ZERO, true)]);
        let plan = plan_frame(&frame, &RenderSettings::default(), HEADLESS).unwrap();
        assert_eq!(plan.shadow_filters(), 1 << 2, "both maps use the default PCF 3x3");
        let mut mixed = frame.clone();
        mixed.lights[1].shadow.filter = ShadowFilter::Pcss;
        let plan = plan_frame(&mixed, &RenderSettings::default(), HEADLESS).unwrap();
        assert_eq!(plan.shadow_filters(), 1 << 2 | 1 << 5);
        let plan = plan_frame(&frame, &RenderSettings::from_assignments(&["shadows=off"]).unwrap(), HEADLESS);
        assert_eq!(plan.unwrap().shadow_filters(), 0, "no maps, no shadow code");
    }

    #[test]
    fn a_scene_with_a_skybox_calls_for_the_sky_pass() {
        let mut frame = scene(vec![sun(false)], vec![draw(Vec3::ZERO, true)]);
        frame.skybox = true;
        assert_eq!(passes(&frame, &["bloom=off"], HEADLESS), ["forward", "sky", "tonemap", "readback"]);
        assert_eq!(passes(&frame, &["bloom=off", "sky=off"], HEADLESS), ["forward", "tonemap", "readback"]);
    }

    #[test]
    fn forced_passes_keep_what_culling_drops() {
        let away = scene(vec![spot_at(Vec3::Y * 4.0, Vec3::Y)], vec![draw(Vec3::ZERO, true)]);
        assert_eq!(passes(&away, &["bloom_intensity=0"], HEADLESS), ["forward", "tonemap", "readback"]);
        let forced = passes(&away, &["bloom_intensity=0", "bloom_levels=1", "force_passes=on"], HEADLESS);
        assert_eq!(forced, ["shadow 0", "forward", "sky", "bloom bright", "tonemap", "readback"]);
    }

    /// Where the world origin lands in shadow-map texels.
    fn origin_texel(view: &ShadowView) -> Vec2 {
        let clip = view.clip_from_world() * Vec4::W;
        (clip.truncate().truncate() / clip.w) * 0.5 * view.extent.0 as f32
    }

    #[test]
    fn directional_map_moves_in_whole_texels_and_keeps_its_size_as_the_camera_moves() {
        let sun = FrameLight { casts_shadows: true, ..sun(true) };
        // A large scene the camera sees only part of: the map follows the camera.
        let bounds = Aabb::new(Vec3::new(-200.0, 0.0, -200.0), Vec3::new(200.0, 5.0, 200.0));
        let settings = RenderSettings::default();
        let mut camera = scene(vec![], vec![]).camera;
        camera.near = 0.5;
        let first = shadow_view(0, &sun, &bounds, &camera, 1.5, &settings).unwrap();
        assert!(first.params.x < 400.0 / 2048.0, "fitted to the view, not the whole scene");
        let mut moved = 0;
        for step in 1..40 {
            let offset = Vec3::new(0.013 * step as f32, 0.0, -0.007 * step as f32);
            let mut c = camera;
            c.eye += offset;
            c.target += offset + Vec3::new(0.0, 0.0, 0.01 * step as f32);
            let view = shadow_view(0, &sun, &bounds, &c, 1.5, &settings).unwrap();
            assert_eq!(view.params.x, first.params.x, "texel size unchanged by small moves");
            let shift = origin_texel(&view) - origin_texel(&first);
            assert!((shift - shift.round()).abs().max_element() < 2e-2, "shift {shift} is not whole texels");
            moved += (shift.abs().max_element() > 0.5) as i32;
        }
        assert!(moved > 0, "the map followed the camera");
    }
}
