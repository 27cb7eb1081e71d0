//! The DFG lookup table of the split-sum approximation, generated on the device at start-up by
//! shaders-glsl/dfg_lut.comp: per (N.V, perceptual roughness), the GGX lobe's directional albedo
//! for f0 = 0 and f0 = 1. The lit passes read it for the ambient specular term and for
//! multiple-scattering energy compensation.

use crate::context::Device;
use crate::error::VkResult;
use crate::pipelines::{DescriptorPool, DescriptorSetLayout, Pipeline, PipelineCache, PipelineLayout};
use crate::resources::{Image, ImageDesc, Sampler, SamplerDesc};
use crate::shaders::ShaderLibrary;
use crate::sync::{image_barrier, ImageAccess};
use ash::vk;
use std::sync::Arc;

/// Texels per side: the albedo varies smoothly, so 64 x 64 interpolates it to well under 1%
/// (the furnace test checks it).
pub const DFG_SIZE: u32 = 64;

/// GGX samples per texel (a Hammersley set, so the error falls nearly as 1/N).
pub const DFG_SAMPLES: u32 = 1024;

/// The table and the linear, clamping sampler it is read with.
pub struct DfgLut {
    /// RGBA16F, `DFG_SIZE` square; r = the f0 = 0 albedo, g = the f0 = 1 albedo. Left in
    /// [`ImageAccess::SampledShaders`].
    pub image: Image,
    /// Linear filtering, clamped at the edges.
    pub sampler: Sampler,
}

impl DfgLut {
    /// Generates the table (one dispatch, waited for) and returns it, ready to sample.
    pub fn generate(device: &Arc<Device>, shaders: &ShaderLibrary) -> VkResult<DfgLut> {
        let mut desc =
            ImageDesc::texture(DFG_SIZE, DFG_SIZE, vk::Format::R16G16B16A16_SFLOAT, 1).name("dfg lut");
        desc.usage = vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::SAMPLED;
        let image = Image::new(device, desc)?;
        let sampler = Sampler::new(device, SamplerDesc::LINEAR_CLAMP, "dfg lut sampler")?;

        let binding = [vk::DescriptorSetLayoutBinding::default()
            .binding(0)
            .descriptor_type(vk::DescriptorType::STORAGE_IMAGE)
            .descriptor_count(1)
            .stage_flags(vk::ShaderStageFlags::COMPUTE)];
        let set_layout = DescriptorSetLayout::new(device, &binding, "dfg lut set layout")?;
        let pool = DescriptorPool::new(
            device,
            1,
            &[vk::DescriptorPoolSize { ty: vk::DescriptorType::STORAGE_IMAGE, descriptor_count: 1 }],
            "dfg lut descriptor pool",
        )?;
        let set = pool.allocate(set_layout.raw, "dfg lut set")?;
        let info = [vk::DescriptorImageInfo {
            sampler: vk::Sampler::null(),
            image_view: image.view,
            image_layout: vk::ImageLayout::GENERAL,
        }];
        let write = vk::WriteDescriptorSet::default()
            .dst_set(set)
            .dst_binding(0)
            .descriptor_type(vk::DescriptorType::STORAGE_IMAGE)
            .image_info(&info);
        // SAFETY: the set is new and not in use; the view is live.
        unsafe { device.raw.update_descriptor_sets(&[write], &[]) };
        let push = [vk::PushConstantRange::default().stage_flags(vk::ShaderStageFlags::COMPUTE).size(16)];
        let layout = PipelineLayout::new(device, &[set_layout.raw], &push, "dfg lut pipeline layout")?;
        let module = shaders.module(device, "dfg_lut.comp", &[])?;
        let cache = PipelineCache::new(device, None)?;
        let pipeline = Pipeline::compute(device, &cache, &layout, module.raw, "dfg lut pipeline")?;
        let groups = DFG_SIZE.div_ceil(8);
        device.one_shot("dfg lut", |cmd| {
            image_barrier(device, cmd, &image, ImageAccess::Undefined, ImageAccess::StorageCompute);
            // SAFETY: pipeline, layout and set are live and compatible; 16 bytes of push
            // constants as declared.
            unsafe {
                device.raw.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, pipeline.raw);
                device.raw.cmd_bind_descriptor_sets(
                    cmd,
                    vk::PipelineBindPoint::COMPUTE,
                    layout.raw,
                    0,
                    &[set],
                    &[],
                );
                device.raw.cmd_push_constants(
                    cmd,
                    layout.raw,
                    vk::ShaderStageFlags::COMPUTE,
                    0,
                    bytemuck::cast_slice(&[DFG_SAMPLES, 0, 0, 0]),
                );
                device.raw.cmd_dispatch(cmd, groups, groups, 1);
            }
            image_barrier(device, cmd, &image, ImageAccess::StorageCompute, ImageAccess::SampledShaders);
        })?;
        Ok(DfgLut { image, sampler })
    }
}
