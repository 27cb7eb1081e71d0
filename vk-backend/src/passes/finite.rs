//! The finite check (`coal render --check-finite`): a compute pass that counts one colour
//! image's NaN and infinite texels into a counter of a host-visible buffer, recorded inline in
//! the frame right after the image's last writer, so no image has to outlive the frame.

use crate::context::Device;
use crate::error::VkResult;
use crate::pipelines::{DescriptorSetLayout, Pipeline, PipelineCache, PipelineLayout};
use crate::shaders::ShaderLibrary;
use ash::vk;
use std::sync::Arc;

/// Texels per workgroup side (finite_check.comp's local size).
const GROUP: u32 = 8;

/// The check's pipeline and layouts.
pub struct FiniteCheck {
    /// Set 0: the image (combined sampler, binding 0) and the counters (storage buffer, binding 1).
    pub set_layout: DescriptorSetLayout,
    layout: PipelineLayout,
    pipeline: Pipeline,
}

impl FiniteCheck {
    /// Compiles finite_check.comp.
    pub fn new(
        device: &Arc<Device>,
        shaders: &ShaderLibrary,
        cache: &PipelineCache,
    ) -> VkResult<FiniteCheck> {
        let bindings = [
            vk::DescriptorSetLayoutBinding::default()
                .binding(0)
                .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                .descriptor_count(1)
                .stage_flags(vk::ShaderStageFlags::COMPUTE),
            vk::DescriptorSetLayoutBinding::default()
                .binding(1)
                .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                .descriptor_count(1)
                .stage_flags(vk::ShaderStageFlags::COMPUTE),
        ];
        let set_layout = DescriptorSetLayout::new(device, &bindings, "finite check set layout")?;
        let push = [vk::PushConstantRange::default().stage_flags(vk::ShaderStageFlags::COMPUTE).size(16)];
        let layout = PipelineLayout::new(device, &[set_layout.raw], &push, "finite check pipeline layout")?;
        let module = shaders.module(device, "finite_check.comp", &[])?;
        let pipeline = Pipeline::compute(device, cache, &layout, module.raw, "finite check pipeline")?;
        Ok(FiniteCheck { set_layout, layout, pipeline })
    }

    /// Records the dispatch over an image of `extent` bound in `set`, adding to `counter`.
    pub fn record(
        &self,
        device: &Device,
        cmd: vk::CommandBuffer,
        set: vk::DescriptorSet,
        counter: u32,
        extent: vk::Extent2D,
    ) {
        let groups = [extent.width.div_ceil(GROUP), extent.height.div_ceil(GROUP), 1];
        let constants = [counter, 0, 0, 0];
        super::dispatch(
            device,
            cmd,
            (self.pipeline.raw, self.layout.raw),
            set,
            bytemuck::cast_slice(&constants),
            groups,
        );
    }
}
