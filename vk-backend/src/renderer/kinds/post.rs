//! Post-processing, one full-screen secondary each: blur (two separable passes) on the HDR
//! image, then tonemapping into the imported output, and the helpers every post step uses (a
//! step samples up to two inputs; bloom and grayscale run on the same shaders).

use super::{FramePass, PrepareFrame, Prepared};
use crate::error::VkResult;
use crate::passes::post::PostConstants;
use crate::passes::PostShader;
use crate::renderer::record::{attachment_formats, tonemapper_code, FrameImage, Recorder};
use crate::renderer::Renderer;
use ash::vk;
use coal_engine::display_list::{Chunk, PipelineKey};
use coal_engine::graph::{Access, ImageDesc, PassDef, PassKind};
use coal_engine::plan::{ListSpec, OutputKind, Planner};

/// One direction of the separable blur.
pub static BLUR: PassDef = PassDef::graphics("Blur");

/// HDR to display: exposure, the tonemapper, bloom added, the output's transfer.
pub static TONEMAP: PassDef = PassDef::graphics("Tonemap");

/// The blur, when `blur` is above 0: its two passes replace `p.res.hdr`.
pub(super) struct Blur;

impl FramePass for Blur {
    fn kinds(&self) -> &'static [&'static PassDef] {
        static KINDS: &[&PassDef] = &[&BLUR];
        KINDS
    }

    fn declare(&self, p: &mut Planner) {
        let blur = p.settings.blur;
        if blur <= 0.0 {
            return;
        }
        for (name, dir) in [("blur horizontal", [1.0, 0.0]), ("blur vertical", [0.0, 1.0])] {
            let mut blurred = p.graph.create_image(ImageDesc::hdr(name));
            p.graph
                .pass(name, PassKind::new(&BLUR), ListSpec::Post([dir[0], dir[1], blur, 0.0]))
                .read(&p.res.hdr, Access::Sampled)
                .write(&mut blurred, Access::ColorAttachment);
            p.graph.check_finite(&blurred);
            p.res.hdr = blurred;
        }
    }

    fn prepare(&self, r: &mut Renderer, f: &PrepareFrame, index: usize) -> VkResult<Prepared> {
        prepare_post(r, f, index, PostShader::Blur, None)
    }

    fn record(&self, cx: &Recorder, cmd: vk::CommandBuffer, index: usize, prepared: &Prepared, _: &Chunk) {
        record_post(cx, cmd, index, prepared);
    }
}

/// Tonemapping of `p.res.hdr` (with `p.res.bloom` added) into the imported output, left in
/// `p.res.output` for its consumer: a readback, a present, or the editor's UI, which samples it
/// as the viewport.
pub(super) struct Tonemap;

impl FramePass for Tonemap {
    fn kinds(&self) -> &'static [&'static PassDef] {
        static KINDS: &[&PassDef] = &[&TONEMAP];
        KINDS
    }

    fn declare(&self, p: &mut Planner) {
        let (name, initial) = match p.output.kind {
            OutputKind::Readback => ("output", Access::HostRead),
            OutputKind::Present => ("output", Access::Present),
            OutputKind::Ui(_) => ("viewport", Access::Sampled),
        };
        let mut out = p.graph.import_image(ImageDesc::output(name, p.output.format), initial);
        let spec = ListSpec::Fullscreen(PipelineKey::Forward);
        let mut pass = p.graph.pass("tonemap", PassKind::new(&TONEMAP), spec);
        pass.read(&p.res.hdr, Access::Sampled);
        if let Some(bloom) = &p.res.bloom {
            pass.read(bloom, Access::Sampled);
        }
        pass.write(&mut out, Access::ColorAttachment);
        p.res.output = Some(out);
    }

    /// Its constants come from the plan's settings, so a graph built by hand tonemaps too.
    fn prepare(&self, r: &mut Renderer, f: &PrepareFrame, index: usize) -> VkResult<Prepared> {
        let s = &f.plan.settings;
        let bloom = f.plan.graph.passes[index].reads.len() > 1;
        let params =
            [s.exposure, tonemapper_code(s.tonemapper), if bloom { s.bloom_intensity } else { 0.0 }, 0.0];
        prepare_post(r, f, index, PostShader::Tonemap, Some(params))
    }

    fn record(&self, cx: &Recorder, cmd: vk::CommandBuffer, index: usize, prepared: &Prepared, _: &Chunk) {
        record_post(cx, cmd, index, prepared);
    }
}

/// `shader`'s pipeline for pass `index`'s colour format, a set of its (up to two) inputs, and
/// its constants: `params` (or, without, the step's own from its display list, like a blur's
/// direction and width) and the first input's texel.
pub(super) fn prepare_post(
    r: &mut Renderer,
    f: &PrepareFrame,
    index: usize,
    shader: PostShader,
    params: Option<[f32; 4]>,
) -> VkResult<Prepared> {
    let pass = &f.plan.graph.passes[index];
    let Some(&format) = attachment_formats(pass, f.images).0.first() else { return Ok(Prepared::default()) };
    let pipeline = r.post.pipeline(&r.pipeline_cache, shader, format)?;
    let inputs: Vec<&FrameImage> = pass.reads.iter().filter_map(|(id, _)| f.images.get(id)).collect();
    // A depth image is read texel by texel: depth formats need not filter linearly.
    let bind = |i: Option<&&FrameImage>| match i {
        Some(i) if i.format == crate::targets::DEPTH_FORMAT => (i.view, r.nearest_clamp.raw),
        Some(i) => (i.view, r.linear_clamp.raw),
        None => (r.dummy_color.view, r.linear_clamp.raw),
    };
    let bindings = [bind(inputs.first()), bind(inputs.get(1))];
    let set = r.slots[f.slot].image_set_samplers(&r.device, r.post.set_layout.raw, &bindings)?;
    let extent = inputs.first().map_or(vk::Extent2D { width: 1, height: 1 }, |i| i.extent);
    let texel = [1.0 / extent.width as f32, 1.0 / extent.height as f32, 0.0, 0.0];
    let params = params.unwrap_or_else(|| f.plan.lists.get(index).map_or([0.0; 4], |l| l.params));
    let constants = bytemuck::bytes_of(&PostConstants { params, texel, ..PostConstants::default() }).to_vec();
    Ok(Prepared { pipeline: Some(pipeline), sets: vec![Some(set)], constants })
}

/// Records the full-screen triangle with the prepared pipeline, set and constants.
pub(super) fn record_post(cx: &Recorder, cmd: vk::CommandBuffer, index: usize, prepared: &Prepared) {
    let (Some(pipeline), Some(Some(set))) = (prepared.pipeline, prepared.sets.first()) else { return };
    let constants: PostConstants = bytemuck::pod_read_unaligned(&prepared.constants);
    cx.post.record(cmd, pipeline, *set, &constants, cx.extent(index));
}
