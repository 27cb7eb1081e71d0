//! The finite check (`check_finite`): a compute pass counting an image's NaN and infinite
//! texels into its slot of the counters' buffer, recorded in the primary. The counters are
//! zeroed first; the passes that write an image ask for its check once they are declared
//! ([`coal_engine::plan::PlanGraph::check_finite`]), and the output's readback reads them back.

use super::{transfer, FramePass, PrepareFrame, Prepared};
use crate::error::VkResult;
use crate::renderer::record::Recorder;
use crate::renderer::Renderer;
use ash::vk;
use coal_engine::display_list::Chunk;
use coal_engine::graph::{PassDef, PassKind};
use coal_engine::plan::Planner;

/// Counts one image's NaN and infinite texels into counter `counter`.
pub static FINITE_CHECK: PassDef =
    PassDef::compute("FiniteCheck").with_params(&["counter"]).omitted_when("check_finite is off");

/// The counters' clear, and the kind of every check.
pub(super) struct FiniteChecks;

impl FramePass for FiniteChecks {
    fn kinds(&self) -> &'static [&'static PassDef] {
        static KINDS: &[&PassDef] = &[&FINITE_CHECK];
        KINDS
    }

    fn declare(&self, p: &mut Planner) {
        if p.settings.check_finite {
            p.graph.start_finite_checks(PassKind::new(&transfer::CLEAR_BUFFER), &FINITE_CHECK);
        }
    }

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
        let counter = pass.kind.param(0);
        let image = pass.reads.iter().find_map(|(id, _)| cx.images.get(id));
        if let (Some(check), Some(Some(set)), Some(image)) = (cx.finite, prepared.sets.first(), image) {
            check.record(cx.device, cmd, *set, counter, image.extent);
        }
    }
}
