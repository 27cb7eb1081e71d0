//! The descriptor sets of one frame: the frame set (uniforms, shadow maps, lookup table) and
//! each full-screen pass's input images.

use super::record::{post_shader, tonemapper_code, FrameImage};
use super::Renderer;
use crate::error::VkResult;
use crate::passes::post::PostConstants;
use crate::passes::PostShader;
use ash::vk;
use coal_engine::graph::{Access, CompiledPass, PassKind, ResourceId};
use coal_engine::plan::FramePlan;
use std::collections::HashMap;

/// Descriptor sets of one frame, by pass index where per pass.
pub(super) struct FrameSets {
    /// Uniforms, shadow maps and the DFG table: set 0 of the lit passes.
    pub(super) frame: vk::DescriptorSet,
    /// Post-processing passes' inputs and push constants.
    pub(super) post: HashMap<usize, (vk::DescriptorSet, PostConstants)>,
    /// The deferred lighting and sky passes' G-buffer inputs.
    pub(super) gbuffer: HashMap<usize, vk::DescriptorSet>,
    /// Each finite check's image and counters.
    pub(super) finite: HashMap<usize, vk::DescriptorSet>,
}

impl Renderer {
    /// Writes the descriptor sets of `plan` from slot `slot`'s pool (its previous frame retired).
    pub(super) fn frame_sets(
        &mut self,
        slot: usize,
        plan: &FramePlan,
        images: &HashMap<ResourceId, FrameImage>,
    ) -> VkResult<FrameSets> {
        self.slots[slot].reset_descriptors();
        let shadow_views: Vec<vk::ImageView> =
            plan.shadow_maps.iter().filter_map(|id| images.get(id)).map(|i| i.view).collect();
        let frame = self.slots[slot].frame_set(
            &self.device,
            self.forward.frame_layout.raw,
            &shadow_views,
            self.dummy_depth.view,
            [self.shadow_sampler.raw, self.nearest_clamp.raw],
            (self.dfg.image.view, self.dfg.sampler.raw),
        )?;
        let mut post = HashMap::new();
        let mut gbuffer = HashMap::new();
        let mut finite = HashMap::new();
        for (i, pass) in plan.graph.passes.iter().enumerate() {
            if let (PassKind::FiniteCheck { .. }, Some(check)) = (&pass.kind, &self.finite) {
                let image = pass.reads.iter().find_map(|(id, _)| images.get(id));
                let view = image.map_or(self.dummy_color.view, |i| i.view);
                let set = self.slots[slot].finite_set(
                    &self.device,
                    check.set_layout.raw,
                    (view, self.nearest_clamp.raw),
                )?;
                finite.insert(i, set);
            } else if let Some(shader) = post_shader(&pass.kind) {
                post.insert(i, self.post_set(slot, plan, i, shader, images)?);
            } else if let Some(set) = self.gbuffer_set(slot, pass, images)? {
                gbuffer.insert(i, set);
            }
        }
        Ok(FrameSets { frame, post, gbuffer, finite })
    }

    /// A post-processing pass's inputs (up to two images) and its push constants.
    fn post_set(
        &mut self,
        slot: usize,
        plan: &FramePlan,
        index: usize,
        shader: PostShader,
        images: &HashMap<ResourceId, FrameImage>,
    ) -> VkResult<(vk::DescriptorSet, PostConstants)> {
        let pass = &plan.graph.passes[index];
        let inputs: Vec<&FrameImage> = pass.reads.iter().filter_map(|(id, _)| images.get(id)).collect();
        let a = inputs.first().map_or(self.dummy_color.view, |i| i.view);
        let b = inputs.get(1).map_or(self.dummy_color.view, |i| i.view);
        let set = self.slots[slot].image_set(
            &self.device,
            self.post.set_layout.raw,
            &[a, b],
            self.linear_clamp.raw,
        )?;
        let extent = inputs.first().map_or(vk::Extent2D { width: 1, height: 1 }, |i| i.extent);
        let texel = [1.0 / extent.width as f32, 1.0 / extent.height as f32, 0.0, 0.0];
        let s = &plan.settings;
        let params = match shader {
            PostShader::Tonemap => [
                s.exposure,
                tonemapper_code(s.tonemapper),
                if inputs.len() > 1 { s.bloom_intensity } else { 0.0 },
                0.0,
            ],
            PostShader::BloomBright => [s.bloom_threshold, 0.0, 0.0, 0.0],
            // The plan carries the step's own parameters (a blur's direction and width).
            _ => plan.lists.get(index).map_or([0.0; 4], |l| l.params),
        };
        Ok((set, PostConstants { params, texel }))
    }

    /// The G-buffer set of the deferred lighting or sky pass; `None` for other passes.
    fn gbuffer_set(
        &mut self,
        slot: usize,
        pass: &CompiledPass,
        images: &HashMap<ResourceId, FrameImage>,
    ) -> VkResult<Option<vk::DescriptorSet>> {
        let mut sampled =
            pass.reads.iter().filter(|(_, a)| *a == Access::Sampled).filter_map(|(id, _)| images.get(id));
        let layout = self.deferred.gbuffer_layout.raw;
        let set = match pass.kind {
            // Nearest: the lighting pass reads texels exactly, and D32 depth cannot be filtered.
            PassKind::Lighting => {
                let views: Vec<vk::ImageView> = sampled.map(|i| i.view).collect();
                self.slots[slot].image_set(&self.device, layout, &views, self.nearest_clamp.raw)?
            }
            // The sky reads the depth at the G-buffer set's depth binding, and the skybox, if the
            // scene has one, at its first (filtered, wrapping around the horizon).
            PassKind::Skybox => {
                let depth = sampled.next().map_or(self.dummy_depth.view, |i| i.view);
                let sky = self.scene.as_ref().and_then(|s| s.skybox.as_ref()).map(|i| i.view);
                let bindings = [
                    (sky.unwrap_or(self.dummy_color.view), self.linear_repeat.raw),
                    (self.dummy_color.view, self.nearest_clamp.raw),
                    (depth, self.nearest_clamp.raw),
                ];
                self.slots[slot].image_set_samplers(&self.device, layout, &bindings)?
            }
            _ => return Ok(None),
        };
        Ok(Some(set))
    }
}
