//! Transfer passes recorded in the primary: zeroing a buffer, copying an image into a buffer.

use super::{PassExec, Prepared};
use crate::readback::whole_image_region;
use crate::renderer::record::Recorder;
use ash::vk;
use coal_engine::display_list::Chunk;

/// Fills every buffer the pass writes with zeros (the finite checks' counters).
pub(super) struct ClearBuffer;

impl PassExec for ClearBuffer {
    fn record(&self, cx: &Recorder, cmd: vk::CommandBuffer, index: usize, _: &Prepared, _: &Chunk) {
        for (id, _) in &cx.plan.graph.passes[index].writes {
            let Some(&buffer) = cx.buffers.get(id) else { continue };
            // SAFETY: outside any rendering scope; the buffer is a transfer destination.
            unsafe { cx.device.raw.cmd_fill_buffer(cmd, buffer, 0, vk::WHOLE_SIZE, 0) };
        }
    }
}

/// Copies the image the pass reads into the buffer it writes, tightly packed (a screenshot).
pub(super) struct CopyToBuffer;

impl PassExec for CopyToBuffer {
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
