//! The finite check: a compute pass counting an image's NaN and infinite texels into its slot
//! of the counters' buffer, recorded in the primary.

use super::{PassExec, PrepareFrame, Prepared};
use crate::error::VkResult;
use crate::renderer::record::Recorder;
use crate::renderer::Renderer;
use ash::vk;
use coal_engine::display_list::Chunk;
use coal_engine::graph::PassKind;

/// One image's check.
pub(super) struct FiniteCheckPass;

impl PassExec for FiniteCheckPass {
    fn prepare(&self, r: &mut Renderer, f: &PrepareFrame, index: usize) -> VkResult<Prepared> {
        let Some(check) = &r.finite else { return Ok(Prepared::default()) };
        let pass = &f.plan.graph.passes[index];
        let view =
            pass.reads.iter().find_map(|(id, _)| f.images.get(id)).map_or(r.dummy_color.view, |i| i.view);
        let set = r.slots[f.slot].finite_set(&r.device, check.set_layout.raw, (view, r.nearest_clamp.raw))?;
        Ok(Prepared { pipeline: None, sets: vec![Some(set)], constants: Vec::new() })
    }

    fn record(&self, cx: &Recorder, cmd: vk::CommandBuffer, index: usize, prepared: &Prepared, _: &Chunk) {
        let pass = &cx.plan.graph.passes[index];
        let PassKind::FiniteCheck { index: counter } = pass.kind else { return };
        let image = pass.reads.iter().find_map(|(id, _)| cx.images.get(id));
        if let (Some(check), Some(Some(set)), Some(image)) = (cx.finite, prepared.sets.first(), image) {
            check.record(cx.device, cmd, *set, counter, image.extent);
        }
    }
}
