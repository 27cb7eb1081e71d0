//! History images: each of the graph's histories is two images kept across frames; a frame
//! writes one (`current`) while reading the other (`previous`, what the last frame that used the
//! history wrote), and the next such frame swaps them.

use super::record::FrameImage;
use super::Renderer;
use crate::error::VkResult;
use crate::graph::{map_access, map_format};
use crate::resources::{Image, ImageDesc};
use crate::sync::{image_barrier, ImageAccess};
use ash::vk;
use coal_engine::graph::ResourceId;
use coal_engine::plan::FramePlan;
use std::collections::HashMap;

/// One history's two images.
struct HistoryEntry {
    images: [Image; 2],
    /// Each image's last use.
    access: [ImageAccess; 2],
    /// Which image this frame writes.
    current: usize,
}

/// Every history the frames have used, by the current half's name.
#[derive(Default)]
pub(super) struct Histories {
    entries: HashMap<String, HistoryEntry>,
}

impl Renderer {
    /// The images of `plan`'s histories at `output` size, with each one's use before the frame.
    /// A new history (or one whose size or format changed) starts as zeros.
    pub(super) fn history_images(
        &mut self,
        plan: &FramePlan,
        output: (u32, u32),
    ) -> VkResult<Vec<(ResourceId, FrameImage, ImageAccess)>> {
        let mut images = Vec::new();
        for pair in &plan.graph.histories {
            let Some((_, desc, _)) = plan.graph.images.iter().find(|(id, _, _)| *id == pair.current) else {
                continue;
            };
            let (width, height) = desc.size.resolve(output);
            let format = map_format(desc.format);
            let fits = self.histories.entries.get(&desc.name).is_some_and(|e| {
                let d = &e.images[0].desc;
                (d.width, d.height, d.format) == (width, height, format)
            });
            if !fits {
                let entry = self.new_history(&desc.name, width, height, format)?;
                self.histories.entries.insert(desc.name.clone(), entry);
            }
            let Some(entry) = self.histories.entries.get(&desc.name) else { continue };
            let half = |i: usize| {
                let image = &entry.images[i];
                let view = FrameImage {
                    image: image.raw,
                    view: image.view,
                    extent: image.extent(),
                    format,
                    imported: true,
                    subresource: None,
                };
                (view, entry.access[i])
            };
            let (current, current_access) = half(entry.current);
            let (previous, previous_access) = half(1 - entry.current);
            images.push((pair.current, current, current_access));
            images.push((pair.previous, previous, previous_access));
        }
        Ok(images)
    }

    /// Two zeroed images for a history (the one queue wait of a history's life).
    fn new_history(&self, name: &str, width: u32, height: u32, format: vk::Format) -> VkResult<HistoryEntry> {
        let make = |i: usize| {
            let mut desc = ImageDesc::color_target(width, height, format).name(format!("{name} {i}"));
            desc.usage |= vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::SAMPLED;
            Image::new(&self.device, desc)
        };
        let images = [make(0)?, make(1)?];
        self.device.one_shot("clear history", |cmd| {
            for image in &images {
                image_barrier(&self.device, cmd, image, ImageAccess::Undefined, ImageAccess::TransferDst);
                let range = crate::resources::full_range(&image.desc);
                let black = vk::ClearColorValue { float32: [0.0; 4] };
                // SAFETY: the image is a transfer destination (the barrier above).
                unsafe {
                    self.device.raw.cmd_clear_color_image(
                        cmd,
                        image.raw,
                        vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                        &black,
                        &[range],
                    )
                };
            }
        })?;
        Ok(HistoryEntry { images, access: [ImageAccess::TransferDst; 2], current: 0 })
    }

    /// After `plan`'s frame is submitted: each half's last use is the graph's final access of
    /// it, and the halves swap for the next frame.
    pub(super) fn histories_submitted(&mut self, plan: &FramePlan) {
        for pair in &plan.graph.histories {
            let Some(name) = plan.graph.resource_name(pair.current) else { continue };
            let Some(entry) = self.histories.entries.get_mut(name) else { continue };
            let current = entry.current;
            for (id, i) in [(pair.current, current), (pair.previous, 1 - current)] {
                // A half no kept pass touched keeps its real last use (the graph only knows
                // the nominal one it was imported with).
                let used = (plan.graph.passes.iter())
                    .any(|p| p.reads.iter().chain(&p.writes).any(|(r, _)| *r == id));
                if let Some(access) = plan.graph.final_access(id).filter(|_| used) {
                    entry.access[i] = map_access(access);
                }
            }
            entry.current = 1 - current;
        }
    }
}
