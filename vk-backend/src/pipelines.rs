//! Graphics pipelines from descriptions, and a Vulkan pipeline cache persisted on disk.

use crate::context::Device;
use crate::error::{VkError, VkResult};
use ash::vk;
use std::path::PathBuf;
use std::sync::atomic::{AtomicI64, Ordering};
use std::sync::Arc;

/// A `VkPipelineCache` loaded from and saved to a file, so a second start skips the driver's
/// pipeline compilation.
pub struct PipelineCache {
    /// The Vulkan handle.
    pub raw: vk::PipelineCache,
    path: Option<PathBuf>,
    loaded_bytes: usize,
    device: Arc<Device>,
}

impl PipelineCache {
    /// Opens the cache at `path` (`None`: an in-memory cache). A file written by another driver
    /// or device, or a damaged one, is ignored.
    pub fn new(device: &Arc<Device>, path: Option<PathBuf>) -> VkResult<PipelineCache> {
        let data = path
            .as_ref()
            .and_then(|p| std::fs::read(p).ok())
            .filter(|d| header_matches(d, &device.properties))
            .unwrap_or_default();
        let info = vk::PipelineCacheCreateInfo::default().initial_data(&data);
        // SAFETY: the data's header was checked against this device; the driver validates the rest.
        let raw = unsafe { device.raw.create_pipeline_cache(&info, None) }
            .map_err(VkError::call("vkCreatePipelineCache"))?;
        device.set_name(raw, "pipeline cache");
        Ok(PipelineCache { raw, path, loaded_bytes: data.len(), device: device.clone() })
    }

    /// The cache file under [`crate::default_cache_dir`], or none when caching is off.
    pub fn default_path() -> Option<PathBuf> {
        crate::shaders::default_cache_dir().map(|d| d.join("pipeline_cache.bin"))
    }

    /// How many bytes were loaded from disk (0 on a cold start).
    pub fn loaded_bytes(&self) -> usize {
        self.loaded_bytes
    }

    /// Writes the cache to its file (temporary file, then rename).
    pub fn save(&self) -> VkResult<()> {
        let Some(path) = &self.path else { return Ok(()) };
        // SAFETY: the cache is a live object of this device.
        let data = unsafe { self.device.raw.get_pipeline_cache_data(self.raw) }
            .map_err(VkError::call("vkGetPipelineCacheData"))?;
        let tmp = path.with_extension(format!("tmp{}", std::process::id()));
        let result = path
            .parent()
            .map_or(Ok(()), std::fs::create_dir_all)
            .and_then(|_| std::fs::write(&tmp, &data))
            .and_then(|_| std::fs::rename(&tmp, path));
        if let Err(e) = result {
            tracing::warn!("cannot save the pipeline cache to {}: {e}", path.display());
            let _ = std::fs::remove_file(&tmp);
        }
        Ok(())
    }
}

/// Checks the `VkPipelineCacheHeaderVersionOne` against the device: some drivers crash on
/// foreign data instead of rejecting it.
fn header_matches(data: &[u8], props: &vk::PhysicalDeviceProperties) -> bool {
    let word = |i: usize| data.get(i * 4..i * 4 + 4).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]));
    data.len() >= 32
        && word(1) == Some(vk::PipelineCacheHeaderVersion::ONE.as_raw() as u32)
        && word(2) == Some(props.vendor_id)
        && word(3) == Some(props.device_id)
        && data[16..32] == props.pipeline_cache_uuid
}

impl Drop for PipelineCache {
    fn drop(&mut self) {
        let _ = self.save();
        // SAFETY: pipeline creation calls that used the cache have all returned.
        unsafe { self.device.raw.destroy_pipeline_cache(self.raw, None) };
    }
}

/// A pipeline layout: descriptor set layouts and push constants.
pub struct PipelineLayout {
    /// The Vulkan handle.
    pub raw: vk::PipelineLayout,
    device: Arc<Device>,
}

impl PipelineLayout {
    /// Creates a layout from set layouts and push-constant ranges.
    pub fn new(
        device: &Arc<Device>,
        sets: &[vk::DescriptorSetLayout],
        push_constants: &[vk::PushConstantRange],
        name: &str,
    ) -> VkResult<PipelineLayout> {
        let info =
            vk::PipelineLayoutCreateInfo::default().set_layouts(sets).push_constant_ranges(push_constants);
        // SAFETY: valid create info.
        let raw = unsafe { device.raw.create_pipeline_layout(&info, None) }
            .map_err(VkError::call("vkCreatePipelineLayout"))?;
        device.set_name(raw, name);
        Ok(PipelineLayout { raw, device: device.clone() })
    }
}

impl Drop for PipelineLayout {
    fn drop(&mut self) {
        let raw = self.raw;
        // SAFETY: destroyed once no submission uses it.
        self.device.retire(move |d| unsafe { d.raw.destroy_pipeline_layout(raw, None) });
    }
}

/// A descriptor set layout.
pub struct DescriptorSetLayout {
    /// The Vulkan handle.
    pub raw: vk::DescriptorSetLayout,
    device: Arc<Device>,
}

impl DescriptorSetLayout {
    /// Creates a layout from bindings.
    pub fn new(
        device: &Arc<Device>,
        bindings: &[vk::DescriptorSetLayoutBinding<'_>],
        name: &str,
    ) -> VkResult<DescriptorSetLayout> {
        let info = vk::DescriptorSetLayoutCreateInfo::default().bindings(bindings);
        // SAFETY: valid create info.
        let raw = unsafe { device.raw.create_descriptor_set_layout(&info, None) }
            .map_err(VkError::call("vkCreateDescriptorSetLayout"))?;
        device.set_name(raw, name);
        Ok(DescriptorSetLayout { raw, device: device.clone() })
    }
}

impl Drop for DescriptorSetLayout {
    fn drop(&mut self) {
        let raw = self.raw;
        // SAFETY: destroyed once no submission uses it.
        self.device.retire(move |d| unsafe { d.raw.destroy_descriptor_set_layout(raw, None) });
    }
}

/// A descriptor pool; its sets are freed with it.
pub struct DescriptorPool {
    /// The Vulkan handle.
    pub raw: vk::DescriptorPool,
    /// Sets allocated since the last reset, so a reset or the pool's end can take them off the
    /// device's count ([`Device::resource_counts`]).
    sets: AtomicI64,
    device: Arc<Device>,
}

impl DescriptorPool {
    /// Creates a pool for `max_sets` sets with the given descriptor counts.
    pub fn new(
        device: &Arc<Device>,
        max_sets: u32,
        sizes: &[vk::DescriptorPoolSize],
        name: &str,
    ) -> VkResult<DescriptorPool> {
        let info = vk::DescriptorPoolCreateInfo::default().max_sets(max_sets.max(1)).pool_sizes(sizes);
        // SAFETY: valid create info.
        let raw = unsafe { device.raw.create_descriptor_pool(&info, None) }
            .map_err(VkError::call("vkCreateDescriptorPool"))?;
        device.set_name(raw, name);
        Ok(DescriptorPool { raw, sets: AtomicI64::new(0), device: device.clone() })
    }

    /// Allocates one set of `layout`.
    pub fn allocate(&self, layout: vk::DescriptorSetLayout, name: &str) -> VkResult<vk::DescriptorSet> {
        let layouts = [layout];
        let info = vk::DescriptorSetAllocateInfo::default().descriptor_pool(self.raw).set_layouts(&layouts);
        // SAFETY: the pool is only used from the thread that owns this value.
        let set = unsafe { self.device.raw.allocate_descriptor_sets(&info) }
            .map_err(VkError::call("vkAllocateDescriptorSets"))?[0];
        self.device.set_name(set, name);
        self.sets.fetch_add(1, Ordering::Relaxed);
        self.device.count_descriptor_sets(1);
        Ok(set)
    }

    /// Frees every set allocated from the pool (`vkResetDescriptorPool`). No submission may
    /// still use them.
    pub fn reset(&self) -> VkResult<()> {
        // SAFETY: the caller guarantees no pending submission uses the pool's sets.
        unsafe { self.device.raw.reset_descriptor_pool(self.raw, vk::DescriptorPoolResetFlags::empty()) }
            .map_err(VkError::call("vkResetDescriptorPool"))?;
        self.device.count_descriptor_sets(-self.sets.swap(0, Ordering::Relaxed));
        Ok(())
    }
}

impl Drop for DescriptorPool {
    fn drop(&mut self) {
        // The sets are unusable from here on, whenever the pool itself is destroyed.
        self.device.count_descriptor_sets(-self.sets.swap(0, Ordering::Relaxed));
        let raw = self.raw;
        // SAFETY: destroyed (with its sets) once no submission uses them.
        self.device.retire(move |d| unsafe { d.raw.destroy_descriptor_pool(raw, None) });
    }
}

/// How a pipeline's fragments combine with its colour attachments.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Blend {
    /// The fragment replaces the texel.
    Replace,
    /// Colour over the attachment by the fragment's alpha: src * a + dst * (1 - a); alpha
    /// itself accumulates coverage.
    Alpha,
    /// Colour already multiplied by its alpha (a UI's): src + dst * (1 - a).
    Premultiplied,
}

/// Fixed-function state and formats of a graphics pipeline for dynamic rendering.
///
/// Viewport, scissor, cull mode and front face are dynamic state: a mirrored object flips its
/// front face per draw without another pipeline.
#[derive(Clone, Debug)]
pub struct GraphicsPipelineDesc<'a> {
    /// Vertex shader module.
    pub vertex: vk::ShaderModule,
    /// Fragment shader module; none for depth-only pipelines.
    pub fragment: Option<vk::ShaderModule>,
    /// Vertex buffer bindings.
    pub vertex_bindings: &'a [vk::VertexInputBindingDescription],
    /// Vertex attributes.
    pub vertex_attributes: &'a [vk::VertexInputAttributeDescription],
    /// Colour attachment formats.
    pub color_formats: &'a [vk::Format],
    /// Depth attachment format, or `UNDEFINED` for none.
    pub depth_format: vk::Format,
    /// Depth comparison (`GREATER_OR_EQUAL` with Coal's reversed Z).
    pub depth_compare: vk::CompareOp,
    /// Write depth.
    pub depth_write: bool,
    /// Depth bias set per draw as dynamic state (shadow maps).
    pub depth_bias: bool,
    /// How fragments combine with the attachment.
    pub blend: Blend,
    /// Debug name.
    pub name: &'a str,
}

/// A graphics or compute pipeline.
pub struct Pipeline {
    /// The Vulkan handle.
    pub raw: vk::Pipeline,
    device: Arc<Device>,
}

impl Pipeline {
    /// Creates a graphics pipeline with `layout`, through `cache`.
    pub fn graphics(
        device: &Arc<Device>,
        cache: &PipelineCache,
        layout: &PipelineLayout,
        desc: &GraphicsPipelineDesc<'_>,
    ) -> VkResult<Pipeline> {
        let mut stages = vec![vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::VERTEX)
            .module(desc.vertex)
            .name(c"main")];
        if let Some(fragment) = desc.fragment {
            stages.push(
                vk::PipelineShaderStageCreateInfo::default()
                    .stage(vk::ShaderStageFlags::FRAGMENT)
                    .module(fragment)
                    .name(c"main"),
            );
        }
        let vertex_input = vk::PipelineVertexInputStateCreateInfo::default()
            .vertex_binding_descriptions(desc.vertex_bindings)
            .vertex_attribute_descriptions(desc.vertex_attributes);
        let input_assembly = vk::PipelineInputAssemblyStateCreateInfo::default()
            .topology(vk::PrimitiveTopology::TRIANGLE_LIST);
        let viewport = vk::PipelineViewportStateCreateInfo::default().viewport_count(1).scissor_count(1);
        let raster = vk::PipelineRasterizationStateCreateInfo::default()
            .polygon_mode(vk::PolygonMode::FILL)
            .depth_bias_enable(desc.depth_bias)
            .line_width(1.0);
        let multisample = vk::PipelineMultisampleStateCreateInfo::default()
            .rasterization_samples(vk::SampleCountFlags::TYPE_1);
        let has_depth = desc.depth_format != vk::Format::UNDEFINED;
        let depth = vk::PipelineDepthStencilStateCreateInfo::default()
            .depth_test_enable(has_depth)
            .depth_write_enable(has_depth && desc.depth_write)
            .depth_compare_op(desc.depth_compare);
        let blend_attachments: Vec<_> = desc
            .color_formats
            .iter()
            .map(|_| {
                let state = vk::PipelineColorBlendAttachmentState::default()
                    .color_write_mask(vk::ColorComponentFlags::RGBA);
                let src = match desc.blend {
                    Blend::Replace => return state,
                    Blend::Alpha => vk::BlendFactor::SRC_ALPHA,
                    Blend::Premultiplied => vk::BlendFactor::ONE,
                };
                {
                    state
                        .blend_enable(true)
                        .src_color_blend_factor(src)
                        .dst_color_blend_factor(vk::BlendFactor::ONE_MINUS_SRC_ALPHA)
                        .color_blend_op(vk::BlendOp::ADD)
                        .src_alpha_blend_factor(vk::BlendFactor::ONE)
                        .dst_alpha_blend_factor(vk::BlendFactor::ONE_MINUS_SRC_ALPHA)
                        .alpha_blend_op(vk::BlendOp::ADD)
                }
            })
            .collect();
        let blend = vk::PipelineColorBlendStateCreateInfo::default().attachments(&blend_attachments);
        let mut dynamic_states = vec![
            vk::DynamicState::VIEWPORT,
            vk::DynamicState::SCISSOR,
            vk::DynamicState::CULL_MODE,
            vk::DynamicState::FRONT_FACE,
        ];
        if desc.depth_bias {
            dynamic_states.push(vk::DynamicState::DEPTH_BIAS);
        }
        let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic_states);
        let mut rendering = vk::PipelineRenderingCreateInfo::default()
            .color_attachment_formats(desc.color_formats)
            .depth_attachment_format(desc.depth_format);
        let info = vk::GraphicsPipelineCreateInfo::default()
            .stages(&stages)
            .vertex_input_state(&vertex_input)
            .input_assembly_state(&input_assembly)
            .viewport_state(&viewport)
            .rasterization_state(&raster)
            .multisample_state(&multisample)
            .depth_stencil_state(&depth)
            .color_blend_state(&blend)
            .dynamic_state(&dynamic)
            .layout(layout.raw)
            .push_next(&mut rendering);
        // SAFETY: every state struct lives until the call returns; modules and layout are live.
        let raw = unsafe { device.raw.create_graphics_pipelines(cache.raw, &[info], None) }
            .map_err(|(_, result)| VkError::Call { call: "vkCreateGraphicsPipelines", result })?[0];
        device.set_name(raw, desc.name);
        Ok(Pipeline { raw, device: device.clone() })
    }

    /// Creates a compute pipeline running `module`'s `main` with `layout`, through `cache`, and
    /// names it `name`.
    pub fn compute(
        device: &Arc<Device>,
        cache: &PipelineCache,
        layout: &PipelineLayout,
        module: vk::ShaderModule,
        name: &str,
    ) -> VkResult<Pipeline> {
        let stage = vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::COMPUTE)
            .module(module)
            .name(c"main");
        let info = vk::ComputePipelineCreateInfo::default().stage(stage).layout(layout.raw);
        // SAFETY: the module and layout are live; `info` lives until the call returns.
        let raw = unsafe { device.raw.create_compute_pipelines(cache.raw, &[info], None) }
            .map_err(|(_, result)| VkError::Call { call: "vkCreateComputePipelines", result })?[0];
        device.set_name(raw, name);
        Ok(Pipeline { raw, device: device.clone() })
    }
}

impl Drop for Pipeline {
    fn drop(&mut self) {
        let raw = self.raw;
        // SAFETY: destroyed once no submission uses it.
        self.device.retire(move |d| unsafe { d.raw.destroy_pipeline(raw, None) });
    }
}

/// Takes out of `pipelines` every pipeline whose key `stale` picks (dropping it retires it: it
/// is destroyed once no frame in flight uses it) and returns their keys, for the caller to
/// build again from reloaded shaders.
pub(crate) fn take_stale<K: Clone + Eq + std::hash::Hash>(
    pipelines: &mut std::collections::HashMap<K, Pipeline>,
    stale: impl Fn(&K) -> bool,
) -> Vec<K> {
    let keys: Vec<K> = pipelines.keys().filter(|k| stale(k)).cloned().collect();
    for key in &keys {
        pipelines.remove(key);
    }
    keys
}
