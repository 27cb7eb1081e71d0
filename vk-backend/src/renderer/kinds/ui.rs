//! The editor's UI: the upload of its new texels (transfer, in the primary) and the pass that
//! draws it onto the window (one secondary).

use super::{PassExec, PrepareFrame, Prepared};
use crate::error::VkResult;
use crate::renderer::record::Recorder;
use crate::renderer::Renderer;
use ash::vk;
use coal_engine::display_list::Chunk;

/// Copies the UI's new texels into its textures.
pub(super) struct UiUpload;

impl PassExec for UiUpload {
    fn record(&self, cx: &Recorder, cmd: vk::CommandBuffer, _: usize, _: &Prepared, _: &Chunk) {
        if let Some((ui, pass)) = cx.ui {
            pass.record_uploads(cmd, &ui.prepared);
        }
    }
}

/// Draws the UI's meshes over the cleared window, sampling its textures and the viewport.
pub(super) struct UiDraw;

impl PassExec for UiDraw {
    fn prepare(&self, r: &mut Renderer, f: &PrepareFrame, _: usize) -> VkResult<Prepared> {
        let Some(ui) = f.ui else { return Ok(Prepared::default()) };
        let sets = r.ui_sets(f.slot, ui, f.output)?;
        Ok(Prepared { pipeline: Some(ui.pipeline), sets, constants: Vec::new() })
    }

    fn record(&self, cx: &Recorder, cmd: vk::CommandBuffer, index: usize, prepared: &Prepared, _: &Chunk) {
        if let (Some(pipeline), Some((ui, pass))) = (prepared.pipeline, cx.ui) {
            pass.record(cmd, pipeline, &ui.prepared, &prepared.sets, cx.extent(index));
        }
    }
}
