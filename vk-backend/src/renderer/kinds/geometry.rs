//! The passes that draw the scene's meshes from the camera, chunked over the workers: forward
//! (the opaque scene, lit), the deferred G-buffer, and transparent draws (blended, back to
//! front, lit like forward).

use super::{FramePass, PrepareFrame, Prepared};
use crate::error::VkResult;
use crate::gpu_scene::MaterialUse;
use crate::renderer::record::{attachment_formats, Recorder};
use crate::renderer::Renderer;
use ash::vk;
use coal_engine::display_list::Chunk;
use coal_engine::frustum::Frustum;
use coal_engine::graph::{Access, ClearValue, Format, ImageDesc, PassDef, PassKind};
use coal_engine::plan::{ListSpec, Planner, FAR_DEPTH};
use coal_engine::settings::RenderPath;

/// Forward shading of the opaque scene.
pub static FORWARD: PassDef = PassDef::graphics("Forward");

/// The deferred geometry pass: albedo, normal and depth.
pub static GBUFFER: PassDef = PassDef::graphics("GBuffer");

/// Forward shading of transparent draws over the finished opaque image.
pub static TRANSPARENT: PassDef =
    PassDef::graphics("Transparent").omitted_when("nothing transparent is drawn");

/// The opaque scene on the forward path, into `hdr` and `depth` (cleared).
pub(super) struct Forward;

impl FramePass for Forward {
    fn kinds(&self) -> &'static [&'static PassDef] {
        static KINDS: &[&PassDef] = &[&FORWARD];
        KINDS
    }

    fn declare(&self, p: &mut Planner) {
        if p.settings.path != RenderPath::Forward {
            return;
        }
        let (spec, background) = (p.camera_geometry(true), p.background());
        let mut pass = p.graph.pass("forward", PassKind::new(&FORWARD), spec);
        p.res.read_lighting(&mut pass);
        pass.write_clear(&mut p.res.hdr, Access::ColorAttachment, background).write_clear(
            &mut p.res.depth,
            Access::DepthAttachment,
            FAR_DEPTH,
        );
    }

    fn chunked(&self) -> bool {
        true
    }

    fn prepare(&self, r: &mut Renderer, f: &PrepareFrame, index: usize) -> VkResult<Prepared> {
        prepare_lit(r, f, index, false)
    }

    fn record(
        &self,
        cx: &Recorder,
        cmd: vk::CommandBuffer,
        index: usize,
        prepared: &Prepared,
        chunk: &Chunk,
    ) {
        record_draws(cx, cmd, index, prepared, chunk);
    }
}

/// The opaque scene on the deferred path: the G-buffer's albedo and normal (left in
/// `p.res.gbuffer` for the lighting pass) and `depth`.
pub(super) struct GBuffer;

impl FramePass for GBuffer {
    fn kinds(&self) -> &'static [&'static PassDef] {
        static KINDS: &[&PassDef] = &[&GBUFFER];
        KINDS
    }

    fn declare(&self, p: &mut Planner) {
        if p.settings.path != RenderPath::Deferred {
            return;
        }
        let mut albedo = p.graph.create_image(ImageDesc::output("gbuffer albedo", Format::Rgba8Srgb));
        let mut normal = p.graph.create_image(ImageDesc::output("gbuffer normal", Format::Rgba16Float));
        // Emission and occlusion get a target only when an opaque draw in view has either.
        let frustum = Frustum::from_clip(&p.camera_clip);
        let emission = p
            .frame
            .draws
            .iter()
            .any(|d| d.emission_target && !d.transparent && frustum.intersects(&d.world_aabb));
        let mut emission = emission
            .then(|| p.graph.create_image(ImageDesc::output("gbuffer emission", Format::Rgba16Float)));
        let (spec, background) = (p.camera_geometry(true), p.background());
        let mut pass = p.graph.pass("gbuffer", PassKind::new(&GBUFFER), spec);
        pass.write_clear(&mut albedo, Access::ColorAttachment, background).write_clear(
            &mut normal,
            Access::ColorAttachment,
            background,
        );
        if let Some(e) = emission.as_mut() {
            // No emission and no occlusion where nothing is drawn.
            pass.write_clear(e, Access::ColorAttachment, ClearValue::Color([0.0, 0.0, 0.0, 1.0]));
        }
        pass.write_clear(&mut p.res.depth, Access::DepthAttachment, FAR_DEPTH);
        p.graph.check_finite(&albedo);
        p.graph.check_finite(&normal);
        p.res.gbuffer = vec![albedo, normal];
        if let Some(e) = emission {
            p.graph.check_finite(&e);
            p.res.gbuffer.push(e);
        }
    }

    fn chunked(&self) -> bool {
        true
    }

    fn prepare(&self, r: &mut Renderer, f: &PrepareFrame, index: usize) -> VkResult<Prepared> {
        let pass = &f.plan.graph.passes[index];
        let (colors, _) = attachment_formats(pass, f.images);
        let variant = mask_variant(material_use(r, f, index));
        let pipeline = r.forward.gbuffer_pipeline(&r.shaders, &r.pipeline_cache, &colors, variant)?;
        Ok(Prepared { pipeline: Some(pipeline), sets: vec![Some(f.frame_set)], constants: Vec::new() })
    }

    fn record(
        &self,
        cx: &Recorder,
        cmd: vk::CommandBuffer,
        index: usize,
        prepared: &Prepared,
        chunk: &Chunk,
    ) {
        record_draws(cx, cmd, index, prepared, chunk);
    }
}

/// Transparent draws blend over the opaque image and the sky, back to front; they test the
/// opaque depth (loaded: an earlier pass wrote it) but do not write it.
pub(super) struct Transparent;

impl FramePass for Transparent {
    fn kinds(&self) -> &'static [&'static PassDef] {
        static KINDS: &[&PassDef] = &[&TRANSPARENT];
        KINDS
    }

    fn declare(&self, p: &mut Planner) {
        let frustum = Frustum::from_clip(&p.camera_clip);
        if p.frame.draws.iter().any(|d| d.transparent && frustum.intersects(&d.world_aabb)) {
            let spec = ListSpec::Transparent { clip: p.camera_clip };
            let mut pass = p.graph.pass("transparent", PassKind::new(&TRANSPARENT), spec);
            p.res.read_lighting(&mut pass);
            pass.write(&mut p.res.hdr, Access::ColorAttachment)
                .write(&mut p.res.depth, Access::DepthAttachment);
        }
        // The lit image is complete: forward or lighting, the sky and transparent draws wrote it.
        p.graph.check_finite(&p.res.hdr);
    }

    fn chunked(&self) -> bool {
        true
    }

    fn prepare(&self, r: &mut Renderer, f: &PrepareFrame, index: usize) -> VkResult<Prepared> {
        prepare_lit(r, f, index, true)
    }

    fn record(
        &self,
        cx: &Recorder,
        cmd: vk::CommandBuffer,
        index: usize,
        prepared: &Prepared,
        chunk: &Chunk,
    ) {
        record_draws(cx, cmd, index, prepared, chunk);
    }
}

/// The forward or transparent pipeline for pass `index`'s colour format and the frame's shadow
/// filters, with the frame's set.
fn prepare_lit(r: &mut Renderer, f: &PrepareFrame, index: usize, blended: bool) -> VkResult<Prepared> {
    let pass = &f.plan.graph.passes[index];
    let Some(&format) = attachment_formats(pass, f.images).0.first() else { return Ok(Prepared::default()) };
    let used = material_use(r, f, index);
    let variant = crate::passes::forward::lit_variant(f.plan)
        | mask_variant(used)
        | crate::passes::forward::light_model_bits(f.plan.settings.light_model, used);
    let (shaders, cache) = (&r.shaders, &r.pipeline_cache);
    let pipeline = match blended {
        true => r.forward.transparent_pipeline(shaders, cache, format, variant)?,
        false => r.forward.pipeline(shaders, cache, format, variant)?,
    };
    Ok(Prepared { pipeline: Some(pipeline), sets: vec![Some(f.frame_set)], constants: Vec::new() })
}

/// What the materials pass `index` draws with call for ([`MaterialUse::UNKNOWN`] without a
/// scene).
fn material_use(r: &Renderer, f: &PrepareFrame, index: usize) -> MaterialUse {
    r.scene.as_ref().map_or(MaterialUse::UNKNOWN, |gpu| gpu.material_use([&f.plan.lists[index]]))
}

/// [`VARIANT_ALPHA_MASK`](crate::passes::forward::VARIANT_ALPHA_MASK) when the pass draws an
/// alpha-masked material, else 0.
fn mask_variant(used: MaterialUse) -> u32 {
    if used.masked {
        crate::passes::forward::VARIANT_ALPHA_MASK
    } else {
        0
    }
}

/// Records `chunk` of pass `index`'s draws.
fn record_draws(cx: &Recorder, cmd: vk::CommandBuffer, index: usize, prepared: &Prepared, chunk: &Chunk) {
    let (Some(pipeline), Some(Some(frame_set)), Some(gpu)) =
        (prepared.pipeline, prepared.sets.first(), cx.gpu)
    else {
        return;
    };
    let list = &cx.plan.lists[index];
    let instances = cx.instances(index);
    cx.forward.record_chunk(cmd, pipeline, *frame_set, instances, gpu, list, chunk, cx.extent(index));
}
