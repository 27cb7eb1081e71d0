//! Transfer passes recorded in the primary, declared by the passes that need them: zeroing a
//! buffer (the finite checks' counters), copying an image into a buffer (a screenshot).

use super::{FramePass, Prepared};
use crate::readback::whole_image_region;
use crate::renderer::record::Recorder;
use ash::vk;
use coal_engine::display_list::Chunk;
use coal_engine::graph::PassDef;

/// Fills every buffer the pass writes with zeros.
pub static CLEAR_BUFFER: PassDef = PassDef::transfer("ClearBuffer");

/// Copies the image the pass reads into the buffer it writes.
pub static COPY_TO_BUFFER: PassDef = PassDef::transfer("CopyToBuffer");

/// Runs [`CLEAR_BUFFER`] passes.
pub(super) struct ClearBuffer;

impl FramePass for ClearBuffer {
    fn kinds(&self) -> &'static [&'static PassDef] {
        static KINDS: &[&PassDef] = &[&CLEAR_BUFFER];
        KINDS
    }

    fn record(&self, cx: &Recorder, cmd: vk::CommandBuffer, index: usize, _: &Prepared, _: &Chunk) {
        for (id, _) in &cx.plan.graph.passes[index].writes {
            let Some(&buffer) = cx.buffers.get(id) else { continue };
            // SAFETY: outside any rendering scope; the buffer is a transfer destination.
            unsafe { cx.device.raw.cmd_fill_buffer(cmd, buffer, 0, vk::WHOLE_SIZE, 0) };
        }
    }
}

/// Runs [`COPY_TO_BUFFER`] passes: the copy is tightly packed.
pub(super) struct CopyToBuffer;

impl FramePass for CopyToBuffer {
    fn kinds(&self) -> &'static [&'static PassDef] {
        static KINDS: &[&PassDef] = &[&COPY_TO_BUFFER];
        KINDS
    }

    fn record(&self, cx: &Recorder, cmd: vk::CommandBuffer, index: usize, _: &Prepared, _: &Chunk) {
        let pass = &cx.plan.graph.passes[index];
        let image = pass.reads.iter().find_map(|(id, _)| cx.images.get(id));
        let buffer = pass.writes.iter().find_map(|(id, _)| cx.buffers.get(id));
        let (Some(image), Some(&buffer)) = (image, buffer) else { return };
        let region = whole_image_region(vk::ImageAspectFlags::COLOR, image.extent.width, image.extent.height);
        // SAFETY: outside any rendering scope; the pass's barriers made the image a transfer
        // source and the buffer a transfer destination; the buffer holds every texel.
        unsafe {
            cx.device.raw.cmd_copy_image_to_buffer(
                cmd,
                image.image,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                buffer,
                &[region],
            )
        };
    }
}
