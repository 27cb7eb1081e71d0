//! The deferred path's full-screen passes, one secondary each: the lighting pass, which reads
//! the G-buffer and the depth, and the sky, which fills what no surface covered. Set 0 is the
//! frame's, set 1 the G-buffer's.

use super::{FramePass, PrepareFrame, Prepared};
use crate::error::VkResult;
use crate::gpu_scene::MaterialUse;
use crate::renderer::record::{attachment_formats, Recorder};
use crate::renderer::Renderer;
use ash::vk;
use coal_engine::display_list::{Chunk, PipelineKey};
use coal_engine::graph::{Access, PassDef, PassKind};
use coal_engine::plan::{ListSpec, Planner};

/// Deferred lighting from the G-buffer.
pub static LIGHTING: PassDef = PassDef::graphics("Lighting");

/// The sky, drawn where the depth is still at the far plane.
pub static SKYBOX: PassDef = PassDef::graphics("Skybox").omitted_when("the scene has no skybox (sky=auto)");

/// The lighting pass, after the G-buffer.
pub(super) struct Lighting;

impl FramePass for Lighting {
    fn kinds(&self) -> &'static [&'static PassDef] {
        static KINDS: &[&PassDef] = &[&LIGHTING];
        KINDS
    }

    fn declare(&self, p: &mut Planner) {
        if p.res.gbuffer.is_empty() {
            return;
        }
        let spec = ListSpec::Fullscreen(PipelineKey::Forward);
        let mut pass = p.graph.pass("lighting", PassKind::new(&LIGHTING), spec);
        // In the order of the G-buffer set's bindings: albedo, normal, depth (where the sky
        // reads it too), then the emission target when the G-buffer has one.
        let (surface, emission) = p.res.gbuffer.split_at(p.res.gbuffer.len().min(2));
        for image in surface {
            pass.read(image, Access::Sampled);
        }
        pass.read(&p.res.depth, Access::Sampled);
        for image in emission {
            pass.read(image, Access::Sampled);
        }
        p.res.read_lighting(&mut pass);
        // Full screen: every texel is written (the background where nothing was drawn).
        pass.write(&mut p.res.hdr, Access::ColorAttachment);
    }

    fn prepare(&self, r: &mut Renderer, f: &PrepareFrame, index: usize) -> VkResult<Prepared> {
        prepare_fullscreen(r, f, index, false)
    }

    fn record(&self, cx: &Recorder, cmd: vk::CommandBuffer, index: usize, prepared: &Prepared, _: &Chunk) {
        record_fullscreen(cx, cmd, index, prepared);
    }
}

/// The sky over the lit image, where the settings and the scene call for it.
pub(super) struct Sky;

impl FramePass for Sky {
    fn kinds(&self) -> &'static [&'static PassDef] {
        static KINDS: &[&PassDef] = &[&SKYBOX];
        KINDS
    }

    fn declare(&self, p: &mut Planner) {
        if p.settings.sky_pass(p.frame.skybox) {
            p.graph
                .pass("sky", PassKind::new(&SKYBOX), ListSpec::Fullscreen(PipelineKey::Forward))
                .read(&p.res.depth, Access::Sampled)
                .write(&mut p.res.hdr, Access::ColorAttachment);
        }
    }

    fn prepare(&self, r: &mut Renderer, f: &PrepareFrame, index: usize) -> VkResult<Prepared> {
        prepare_fullscreen(r, f, index, true)
    }

    fn record(&self, cx: &Recorder, cmd: vk::CommandBuffer, index: usize, prepared: &Prepared, _: &Chunk) {
        record_fullscreen(cx, cmd, index, prepared);
    }
}

/// The lighting or (`sky`) the sky pipeline for pass `index`, and its G-buffer set.
fn prepare_fullscreen(r: &mut Renderer, f: &PrepareFrame, index: usize, sky: bool) -> VkResult<Prepared> {
    let pass = &f.plan.graph.passes[index];
    let Some(&format) = attachment_formats(pass, f.images).0.first() else {
        return Ok(Prepared::default());
    };
    let mut sampled =
        pass.reads.iter().filter(|(_, a)| *a == Access::Sampled).filter_map(|(id, _)| f.images.get(id));
    // The lighting pass reads albedo, normal, depth, and the emission target when there is one.
    let emission = !sky && pass.reads.iter().filter(|(_, a)| *a == Access::Sampled).count() == 4;
    let mut variant = crate::passes::forward::lit_variant(f.plan);
    // The light models of whatever the G-buffer passes drew.
    let gbuffer_lists = (f.plan.graph.passes.iter().zip(&f.plan.lists))
        .filter(|(pass, _)| pass.kind.is(&super::GBUFFER))
        .map(|(_, list)| list);
    let used = r.scene.as_ref().map_or(MaterialUse::UNKNOWN, |gpu| gpu.material_use(gbuffer_lists));
    variant |= crate::passes::forward::light_model_bits(f.plan.settings.light_model, used);
    if emission {
        variant |= crate::passes::forward::VARIANT_GBUFFER_EMISSION;
    }
    let (shaders, cache) = (&r.shaders, &r.pipeline_cache);
    let pipeline = if sky {
        r.deferred.sky_pipeline(shaders, cache, format)?
    } else {
        r.deferred.pipeline(shaders, cache, format, variant)?
    };
    let layout = r.deferred.gbuffer_layout.raw;
    // The sky reads the depth at the G-buffer set's depth binding, and the skybox, if the scene
    // has one, at its first (filtered, wrapping around the horizon). The lighting pass reads
    // texels exactly (nearest), and D32 depth cannot be filtered.
    let set = if sky {
        let depth = sampled.next().map_or(r.dummy_depth.view, |i| i.view);
        let sky = r.scene.as_ref().and_then(|s| s.skybox.as_ref()).map(|i| i.view);
        let bindings = [
            (sky.unwrap_or(r.dummy_color.view), r.linear_repeat.raw),
            (r.dummy_color.view, r.nearest_clamp.raw),
            (depth, r.nearest_clamp.raw),
            // Every binding of the layout is written: drivers may read unused ones (lavapipe
            // dereferences them).
            (r.dummy_color.view, r.nearest_clamp.raw),
        ];
        r.slots[f.slot].image_set_samplers(&r.device, layout, &bindings)?
    } else {
        let mut views: Vec<vk::ImageView> = sampled.map(|i| i.view).collect();
        if !emission {
            // Every binding of the layout is written, as for the sky.
            views.push(r.dummy_color.view);
        }
        r.slots[f.slot].image_set(&r.device, layout, &views, r.nearest_clamp.raw)?
    };
    Ok(Prepared { pipeline: Some(pipeline), sets: vec![Some(f.frame_set), Some(set)], constants: Vec::new() })
}

/// Records the full-screen triangle with the prepared pipeline and sets.
fn record_fullscreen(cx: &Recorder, cmd: vk::CommandBuffer, index: usize, prepared: &Prepared) {
    let (Some(pipeline), [Some(frame), Some(gbuffer)]) = (prepared.pipeline, prepared.sets.as_slice()) else {
        return;
    };
    cx.deferred.record(cmd, pipeline, [*frame, *gbuffer], &cx.world_from_clip, cx.extent(index));
}
