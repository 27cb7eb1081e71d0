//! The frame set: set 0 of the lit passes (uniforms, shadow maps, lookup table), written once
//! per frame; each pass kind writes its own sets (`kinds/`).

use super::record::FrameImage;
use super::Renderer;
use crate::error::VkResult;
use ash::vk;
use coal_engine::graph::ResourceId;
use coal_engine::plan::FramePlan;
use std::collections::HashMap;

impl Renderer {
    /// The frame set of `plan` from slot `slot`'s pool (its previous frame retired).
    pub(super) fn frame_set(
        &mut self,
        slot: usize,
        plan: &FramePlan,
        images: &HashMap<ResourceId, FrameImage>,
    ) -> VkResult<vk::DescriptorSet> {
        let shadow_views: Vec<vk::ImageView> =
            plan.shadow_maps.iter().filter_map(|id| images.get(id)).map(|i| i.view).collect();
        self.slots[slot].frame_set(
            &self.device,
            self.forward.frame_layout.raw,
            &shadow_views,
            self.dummy_depth.view,
            [self.shadow_sampler.raw, self.nearest_clamp.raw],
            (self.dfg.image.view, self.dfg.sampler.raw),
        )
    }
}
