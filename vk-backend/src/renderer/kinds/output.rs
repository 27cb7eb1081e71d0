//! Where a headless or windowed frame's image goes once tonemapping has written it: read back
//! to the CPU, or presented. Both are barriers only: the graph leaves the image as the outside
//! needs it, and the pass records nothing.

use super::{FramePass, Prepared};
use crate::renderer::record::Recorder;
use ash::vk;
use coal_engine::display_list::Chunk;
use coal_engine::graph::{Access, PassDef, PassKind};
use coal_engine::plan::{ListSpec, OutputKind, Planner};

/// Hands an image or a buffer to the CPU after the frame (a side effect: never culled).
pub static READBACK: PassDef = PassDef::transfer("Readback");

/// Hands the window's image to the swapchain.
pub static PRESENT: PassDef = PassDef::graphics("Present");

/// The output's readback for headless frames, and the finite checks' counters'.
pub(super) struct Readback;

impl FramePass for Readback {
    fn kinds(&self) -> &'static [&'static PassDef] {
        static KINDS: &[&PassDef] = &[&READBACK];
        KINDS
    }

    fn declare(&self, p: &mut Planner) {
        if let (OutputKind::Readback, Some(out)) = (p.output.kind, &p.res.output) {
            p.graph
                .pass("readback", PassKind::new(&READBACK), ListSpec::None)
                .read(out, Access::TransferSrc)
                .side_effect();
        }
        p.graph.read_back_finite_checks(PassKind::new(&READBACK));
    }

    fn record(&self, _: &Recorder, _: vk::CommandBuffer, _: usize, _: &Prepared, _: &Chunk) {}
}

/// The output's present for windowed frames without a UI (the UI presents its own window).
pub(super) struct Present;

impl FramePass for Present {
    fn kinds(&self) -> &'static [&'static PassDef] {
        static KINDS: &[&PassDef] = &[&PRESENT];
        KINDS
    }

    fn declare(&self, p: &mut Planner) {
        if let (OutputKind::Present, Some(out)) = (p.output.kind, &p.res.output) {
            p.graph
                .pass("present", PassKind::new(&PRESENT), ListSpec::None)
                .read(out, Access::Present)
                .side_effect();
        }
    }

    fn record(&self, _: &Recorder, _: vk::CommandBuffer, _: usize, _: &Prepared, _: &Chunk) {}
}
