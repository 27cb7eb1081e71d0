//! The frame set: set 0 of the lit passes (uniforms, shadow maps, lookup table, lights and
//! their culled lists), written once per frame; each pass kind writes its own sets (`kinds/`).

use super::record::FrameImage;
use super::Renderer;
use crate::error::VkResult;
use crate::passes::frame_set::FrameSetContents;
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
        let view = |id: Option<ResourceId>| id.and_then(|id| images.get(&id)).map(|i| i.view);
        let frame_slot = &self.slots[slot];
        let contents = FrameSetContents {
            uniforms: frame_slot.uniforms.raw,
            lights: frame_slot.lights.lights.view,
            clusters: frame_slot.lights.cluster_views(),
            shadow_views: frame_slot.lights.shadow_views.raw,
            shadow_maps: [view(plan.shadow_maps.sun), view(plan.shadow_maps.atlas)],
            fallback: self.dummy_depth.view,
            samplers: [self.shadow_sampler.raw, self.nearest_clamp.raw, self.shadow_nearest_sampler.raw],
            dfg: (self.dfg.image.view, self.dfg.sampler.raw),
        };
        frame_slot.frame_set(&self.device, self.forward.frame_layout.raw, &contents)
    }
}
