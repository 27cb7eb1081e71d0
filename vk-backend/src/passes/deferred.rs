//! The deferred lighting pass: one full-screen triangle that shades every pixel of the G-buffer
//! with the forward pass's lighting code (shaders-glsl/shading.glsl). The sky pass shares its
//! layout (the frame set, a set of up to three images, a clip-to-world matrix).

use crate::context::Device;
use crate::error::VkResult;
use crate::passes::{fullscreen_desc, record_fullscreen};
use crate::pipelines::{DescriptorSetLayout, Pipeline, PipelineCache, PipelineLayout};
use crate::shaders::{ShaderLibrary, ShaderModule};
use ash::vk;
use std::collections::HashMap;
use std::sync::Arc;

/// Layouts, shaders and pipelines of deferred lighting.
pub struct DeferredLighting {
    device: Arc<Device>,
    /// Set 1: albedo, normal and depth of the G-buffer, and its emission target when it has one.
    pub gbuffer_layout: DescriptorSetLayout,
    layout: PipelineLayout,
    vertex: ShaderModule,
    /// deferred_lighting.frag per shader variant (shadow filters and G-buffer emission, see
    /// [`super::forward::variant_module`]), compiled on first use.
    fragments: HashMap<u32, ShaderModule>,
    sky_fragment: ShaderModule,
    /// Keyed by (sky, shadow filters, format).
    pipelines: HashMap<(bool, u32, vk::Format), Pipeline>,
}

impl DeferredLighting {
    /// Compiles the shaders; set 0 is the forward pass's frame set (`frame_layout`).
    pub fn new(
        device: &Arc<Device>,
        shaders: &ShaderLibrary,
        frame_layout: vk::DescriptorSetLayout,
    ) -> VkResult<Self> {
        let binding = |b| {
            vk::DescriptorSetLayoutBinding::default()
                .binding(b)
                .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                .descriptor_count(1)
                .stage_flags(vk::ShaderStageFlags::FRAGMENT)
        };
        let gbuffer_layout = DescriptorSetLayout::new(
            device,
            &[binding(0), binding(1), binding(2), binding(3)],
            "gbuffer set layout",
        )?;
        let push =
            [vk::PushConstantRange { stage_flags: vk::ShaderStageFlags::FRAGMENT, offset: 0, size: 64 }];
        let layout = PipelineLayout::new(
            device,
            &[frame_layout, gbuffer_layout.raw],
            &push,
            "deferred lighting layout",
        )?;
        Ok(DeferredLighting {
            device: device.clone(),
            gbuffer_layout,
            layout,
            vertex: shaders.module(device, "fullscreen.vert", &[])?,
            fragments: HashMap::new(),
            sky_fragment: shaders.module(device, "sky.frag", &[])?,
            pipelines: HashMap::new(),
        })
    }

    /// Compiles again the shaders `changed` names and rebuilds the pipelines made from them
    /// (the old ones retire once no frame in flight uses them); returns how many.
    pub(crate) fn reload(
        &mut self,
        shaders: &ShaderLibrary,
        cache: &PipelineCache,
        changed: &dyn Fn(&str) -> bool,
    ) -> VkResult<usize> {
        let vertex = changed("fullscreen.vert");
        if vertex {
            self.vertex = shaders.module(&self.device, "fullscreen.vert", &[])?;
        }
        if changed("sky.frag") {
            self.sky_fragment = shaders.module(&self.device, "sky.frag", &[])?;
        }
        if changed("deferred_lighting.frag") {
            self.fragments.clear();
        }
        let stale = crate::pipelines::take_stale(&mut self.pipelines, |(sky, ..)| {
            vertex || changed(if *sky { "sky.frag" } else { "deferred_lighting.frag" })
        });
        for &(sky, filters, format) in &stale {
            self.pipeline_for(shaders, cache, sky, filters, format)?;
        }
        Ok(stale.len())
    }

    /// The lighting pipeline writing `format` with the shader `variant` (the frame's shadow
    /// filters, and whether the G-buffer has an emission target), created on first use.
    pub fn pipeline(
        &mut self,
        shaders: &ShaderLibrary,
        cache: &PipelineCache,
        format: vk::Format,
        filters: u32,
    ) -> VkResult<vk::Pipeline> {
        self.pipeline_for(shaders, cache, false, filters, format)
    }

    /// The sky pipeline writing `format` (set 1 binding 2: the scene depth).
    pub fn sky_pipeline(
        &mut self,
        shaders: &ShaderLibrary,
        cache: &PipelineCache,
        format: vk::Format,
    ) -> VkResult<vk::Pipeline> {
        self.pipeline_for(shaders, cache, true, 0, format)
    }

    fn pipeline_for(
        &mut self,
        shaders: &ShaderLibrary,
        cache: &PipelineCache,
        sky: bool,
        filters: u32,
        format: vk::Format,
    ) -> VkResult<vk::Pipeline> {
        if let Some(p) = self.pipelines.get(&(sky, filters, format)) {
            return Ok(p.raw);
        }
        let fragment = if sky {
            self.sky_fragment.raw
        } else {
            super::forward::variant_module(
                &mut self.fragments,
                &self.device,
                shaders,
                "deferred_lighting.frag",
                filters,
            )?
        };
        let formats = [format];
        let pipeline = Pipeline::graphics(
            &self.device,
            cache,
            &self.layout,
            &fullscreen_desc(
                self.vertex.raw,
                fragment,
                &formats,
                &format!("{} pipeline {format:?}", if sky { "sky" } else { "deferred lighting" }),
            ),
        )?;
        let raw = pipeline.raw;
        self.pipelines.insert((sky, filters, format), pipeline);
        Ok(raw)
    }

    /// Records the lighting of the whole target.
    pub fn record(
        &self,
        cmd: vk::CommandBuffer,
        pipeline: vk::Pipeline,
        sets: [vk::DescriptorSet; 2],
        world_from_clip: &glam::Mat4,
        extent: vk::Extent2D,
    ) {
        let push = world_from_clip.to_cols_array();
        record_fullscreen(
            &self.device.raw,
            cmd,
            pipeline,
            self.layout.raw,
            &sets,
            vk::ShaderStageFlags::FRAGMENT,
            bytemuck::bytes_of(&push),
            extent,
        );
    }
}
