//! The UI's part of a frame: the UI handed over for the next windowed frame, its textures and
//! buffers made ready before recording, and the window screenshot the graph can copy out.

use super::record::FrameImage;
use super::{FrameTarget, Renderer};
use crate::error::{VkError, VkResult};
use crate::graph::unmap_format;
use crate::passes::ui::UiPrepared;
use crate::passes::UiPass;
use crate::readback::ReadbackImage;
use crate::resources::{Buffer, BufferDesc};
use crate::sync::ImageAccess;
use ash::vk;
use coal_engine::graph::ResourceId;
use coal_engine::plan::{FramePlan, UiOutput};
use coal_engine::ui::{UiFilter, UiFrame, UiTexture};
use std::collections::HashMap;

/// The UI's state across frames.
#[derive(Default)]
pub(super) struct UiState {
    /// The UI pass's pipelines, textures and buffers, made on the first frame with a window.
    pass: Option<UiPass>,
    /// The UI handed over for the next windowed frame.
    pending: Option<UiFrame>,
    /// Textures the UI let go of, freed after the frame being prepared.
    frees: Vec<u64>,
    /// The textures the frame being prepared updates, in the plan's import order.
    textures: Vec<u64>,
    /// A window screenshot asked for or in flight.
    screenshot: Screenshot,
    /// The texture changes of the frame being prepared, until it is submitted: a frame that
    /// fails on the way gives them back to the next one (egui counts them as applied).
    unsent: Option<UiFrame>,
}

/// A window screenshot: asked for, then being copied by a frame in flight.
#[derive(Default)]
struct Screenshot {
    requested: bool,
    in_flight: Option<(u64, Buffer, vk::Extent2D, vk::Format)>,
    /// The buffer the next frame copies into (made while preparing it).
    buffer: Option<Buffer>,
}

/// This frame's UI, prepared: the draws' pipeline, buffers and copies.
pub(super) struct FrameUi {
    pub(super) pipeline: vk::Pipeline,
    pub(super) prepared: UiPrepared,
}

impl Renderer {
    /// Hands over the UI to draw in the next frame that has a window. A UI not yet drawn (its
    /// frame was skipped) is merged: its texture updates are kept, its drawing replaced.
    pub fn set_ui(&mut self, mut ui: UiFrame) {
        let dropped = ui.sanitize();
        if dropped > 0 {
            tracing::warn!("UI frame: {dropped} malformed meshes or texture updates dropped");
        }
        if let Some(mut unsent) = self.ui.unsent.take() {
            // The last frame that took a UI failed before its submission.
            if let Some(pending) = self.ui.pending.take() {
                unsent.merge(pending);
            }
            self.ui.pending = Some(unsent);
        }
        match self.ui.pending.as_mut() {
            Some(pending) => pending.merge(ui),
            None => self.ui.pending = Some(ui),
        }
    }

    /// Asks the next windowed frame to copy the finished window image out
    /// ([`Renderer::take_screenshot`] returns it).
    pub fn request_screenshot(&mut self) {
        self.ui.screenshot.requested = true;
    }

    /// The window image of the frame that copied one, waiting for that frame to finish; `None`
    /// if no frame has copied one since the last call.
    pub fn take_screenshot(&mut self) -> VkResult<Option<ReadbackImage>> {
        let Some((value, buffer, extent, format)) = self.ui.screenshot.in_flight.take() else {
            return Ok(None);
        };
        self.device.wait_for(value)?;
        let n = extent.width as usize * extent.height as usize * 4;
        Ok(Some(ReadbackImage {
            width: extent.width,
            height: extent.height,
            format,
            data: buffer.mapped()[..n].to_vec(),
        }))
    }

    /// What the UI's passes need of the plan for a frame onto `window`.
    pub(super) fn ui_output(&self, window: vk::Format) -> UiOutput {
        let uploads = self.ui.pending.as_ref().map_or(0, |ui| ui.updated_textures().len());
        UiOutput {
            format: unmap_format(window),
            uploads: uploads as u32,
            screenshot: self.ui.screenshot.requested,
        }
    }

    /// Makes this frame's UI textures exist and fills the slot's buffers with the UI planned
    /// for; `None` without a UI in the plan.
    pub(super) fn prepare_ui(
        &mut self,
        slot: usize,
        plan: &FramePlan,
        target: &FrameTarget,
    ) -> VkResult<Option<FrameUi>> {
        let (Some(imports), Some(window)) = (plan.ui.as_ref(), target.window) else { return Ok(None) };
        let ui = self.ui.pending.take().unwrap_or_default();
        let updated = ui.updated_textures();
        if updated.len() != imports.textures.len() {
            self.ui.pending = Some(ui);
            return Err(VkError::Graph("the UI changed between planning and executing the frame".into()));
        }
        // Kept until the frame is submitted: if anything below fails, the next frame gets them.
        let (updates, frees) = (ui.updates.clone(), ui.frees.clone());
        self.ui.unsent = Some(UiFrame { updates, frees, ..UiFrame::default() });
        if self.ui.pass.is_none() {
            self.ui.pass = Some(UiPass::new(&self.device, &self.shaders, super::FRAMES_IN_FLIGHT)?);
        }
        let Some(pass) = self.ui.pass.as_mut() else { return Ok(None) };
        pass.create_textures(&ui)?;
        let srgb = matches!(window.format, vk::Format::B8G8R8A8_SRGB | vk::Format::R8G8B8A8_SRGB);
        let prepared = pass.prepare(slot, &ui, window.extent, srgb)?;
        let pipeline = pass.pipeline(&self.pipeline_cache, window.format)?;
        // Freed after this frame: it was built before the UI let go of them.
        self.ui.frees.extend(ui.frees.iter().copied());
        self.ui.textures = updated;
        if imports.screenshot.is_some() {
            let size = u64::from(window.extent.width) * u64::from(window.extent.height) * 4;
            self.ui.screenshot.buffer =
                Some(Buffer::new(&self.device, BufferDesc::readback(size).name("screenshot"))?);
        }
        Ok(Some(FrameUi { pipeline, prepared }))
    }

    /// The UI's imported images: the window, and each updated texture; with how each was last
    /// used before this frame.
    pub(super) fn ui_images(
        &self,
        plan: &FramePlan,
        target: &FrameTarget,
    ) -> Vec<(ResourceId, FrameImage, ImageAccess)> {
        let (Some(imports), Some(window)) = (plan.ui.as_ref(), target.window) else { return Vec::new() };
        let image = |image, view, extent, format| FrameImage {
            image,
            view,
            extent,
            format,
            imported: true,
            subresource: None,
        };
        let mut images = vec![(
            imports.window,
            image(window.image, window.view, window.extent, window.format),
            ImageAccess::Acquired,
        )];
        let textures = self.ui.pass.as_ref().map(|u| &u.textures);
        for (id, key) in imports.textures.iter().zip(&self.ui.textures) {
            let Some(t) = textures.and_then(|t| t.get(key)) else { continue };
            let i = &t.image;
            images.push((*id, image(i.raw, i.view, i.extent(), i.desc.format), t.access));
        }
        images
    }

    /// The screenshot buffer of a plan that copies the window, as a graph buffer.
    pub(super) fn ui_buffers(&self, plan: &FramePlan) -> Option<(ResourceId, vk::Buffer)> {
        let id = plan.ui.as_ref()?.screenshot?;
        Some((id, self.ui.screenshot.buffer.as_ref()?.raw))
    }

    /// After the frame is submitted as `value`: the updated textures are sampled now, the
    /// screenshot is in flight, and textures the UI let go of are freed once unused.
    pub(super) fn ui_submitted(&mut self, value: u64, target: &FrameTarget) {
        self.ui.unsent = None;
        if let Some(pass) = self.ui.pass.as_mut() {
            for key in std::mem::take(&mut self.ui.textures) {
                if let Some(t) = pass.textures.get_mut(&key) {
                    t.access = ImageAccess::SampledFragment;
                }
            }
            pass.free(&std::mem::take(&mut self.ui.frees));
        }
        if let (Some(buffer), Some(window)) = (self.ui.screenshot.buffer.take(), target.window) {
            self.ui.screenshot.requested = false;
            self.ui.screenshot.in_flight = Some((value, buffer, window.extent, window.format));
        }
    }

    /// Per draw of the UI pass, the set of its texture from slot `slot`'s pool (one per texture);
    /// `None` for a texture that does not exist.
    pub(super) fn ui_sets(
        &mut self,
        slot: usize,
        ui: &FrameUi,
        viewport: Option<&FrameImage>,
    ) -> VkResult<Vec<Option<vk::DescriptorSet>>> {
        let Some(pass) = self.ui.pass.as_ref() else { return Ok(Vec::new()) };
        let mut sets: HashMap<UiTexture, Option<vk::DescriptorSet>> = HashMap::new();
        let mut out = Vec::with_capacity(ui.prepared.draws.len());
        for draw in &ui.prepared.draws {
            if let Some(set) = sets.get(&draw.texture) {
                out.push(*set);
                continue;
            }
            let binding = match draw.texture {
                UiTexture::Viewport => viewport.map(|v| (v.view, self.linear_clamp.raw)),
                UiTexture::Managed(key) => pass.textures.get(&key).map(|t| {
                    let sampler = match t.filter {
                        UiFilter::Linear => self.linear_clamp.raw,
                        UiFilter::Nearest => self.nearest_clamp.raw,
                    };
                    (t.image.view, sampler)
                }),
            };
            let set = match binding {
                Some(b) => {
                    Some(self.slots[slot].image_set_samplers(&self.device, pass.set_layout.raw, &[b])?)
                }
                None => None,
            };
            sets.insert(draw.texture, set);
            out.push(set);
        }
        Ok(out)
    }
}

impl UiState {
    /// The UI pass, once a frame with a window has made it.
    pub(super) fn pass(&self) -> Option<&UiPass> {
        self.pass.as_ref()
    }

    /// The UI pass to rebuild after a shader reload.
    pub(super) fn pass_mut(&mut self) -> Option<&mut UiPass> {
        self.pass.as_mut()
    }
}
