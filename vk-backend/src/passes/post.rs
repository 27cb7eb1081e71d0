//! Full-screen post-processing passes (bloom chain, tonemapping) sharing one layout: two input
//! textures and a few constants.

use crate::context::Device;
use crate::error::VkResult;
use crate::passes::{fullscreen_desc, record_fullscreen};
use crate::pipelines::{DescriptorSetLayout, Pipeline, PipelineCache, PipelineLayout};
use crate::shaders::{ShaderLibrary, ShaderModule};
use ash::vk;
use std::collections::HashMap;
use std::sync::Arc;

/// The fragment shader of a post pass.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PostShader {
    /// HDR (+ bloom) to the output.
    Tonemap,
    /// Threshold and halve.
    BloomBright,
    /// 13-tap downsample.
    BloomDown,
    /// Tent upsample plus the level's downsample.
    BloomUp,
    /// One direction of a separable Gaussian.
    Blur,
    /// Rec. 709 luminance.
    Grayscale,
    /// The editor's ground grid over the HDR image.
    Grid,
}

impl PostShader {
    fn file(self) -> &'static str {
        match self {
            PostShader::Tonemap => "tonemap.frag",
            PostShader::BloomBright => "bloom_bright.frag",
            PostShader::BloomDown => "bloom_down.frag",
            PostShader::BloomUp => "bloom_up.frag",
            PostShader::Blur => "blur.frag",
            PostShader::Grayscale => "grayscale.frag",
            PostShader::Grid => "grid.frag",
        }
    }
}

/// `PostConstants` of post.glsl.
#[repr(C)]
#[derive(Clone, Copy, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct PostConstants {
    /// Per-shader parameters (see post.glsl).
    pub params: [f32; 4],
    /// Texel size of the first input.
    pub texel: [f32; 4],
    /// A matrix for the shaders that need one (the grid's world-from-clip).
    pub matrix: [[f32; 4]; 4],
}

/// Layout, shaders and pipelines (per shader and output format) of the post passes.
pub struct PostPass {
    device: Arc<Device>,
    /// Set 0: two combined image samplers.
    pub set_layout: DescriptorSetLayout,
    layout: PipelineLayout,
    vertex: ShaderModule,
    fragments: HashMap<PostShader, ShaderModule>,
    pipelines: HashMap<(PostShader, vk::Format), Pipeline>,
}

impl PostPass {
    /// Compiles every post shader.
    pub fn new(device: &Arc<Device>, shaders: &ShaderLibrary) -> VkResult<PostPass> {
        let binding = |b| {
            vk::DescriptorSetLayoutBinding::default()
                .binding(b)
                .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                .descriptor_count(1)
                .stage_flags(vk::ShaderStageFlags::FRAGMENT)
        };
        let set_layout = DescriptorSetLayout::new(device, &[binding(0), binding(1)], "post set layout")?;
        let push = [vk::PushConstantRange {
            stage_flags: vk::ShaderStageFlags::FRAGMENT,
            offset: 0,
            size: std::mem::size_of::<PostConstants>() as u32,
        }];
        let layout = PipelineLayout::new(device, &[set_layout.raw], &push, "post pipeline layout")?;
        let mut fragments = HashMap::new();
        for shader in [
            PostShader::Tonemap,
            PostShader::BloomBright,
            PostShader::BloomDown,
            PostShader::BloomUp,
            PostShader::Blur,
            PostShader::Grayscale,
            PostShader::Grid,
        ] {
            fragments.insert(shader, shaders.module(device, shader.file(), &[])?);
        }
        Ok(PostPass {
            device: device.clone(),
            set_layout,
            layout,
            vertex: shaders.module(device, "fullscreen.vert", &[])?,
            fragments,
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
        let shaders_changed: Vec<PostShader> =
            self.fragments.keys().copied().filter(|s| changed(s.file())).collect();
        for shader in &shaders_changed {
            self.fragments.insert(*shader, shaders.module(&self.device, shader.file(), &[])?);
        }
        let stale =
            crate::pipelines::take_stale(&mut self.pipelines, |(s, _)| vertex || shaders_changed.contains(s));
        for &(shader, format) in &stale {
            self.pipeline(cache, shader, format)?;
        }
        Ok(stale.len())
    }

    /// The pipeline of `shader` writing `format`, created on first use.
    pub fn pipeline(
        &mut self,
        cache: &PipelineCache,
        shader: PostShader,
        format: vk::Format,
    ) -> VkResult<vk::Pipeline> {
        if let Some(p) = self.pipelines.get(&(shader, format)) {
            return Ok(p.raw);
        }
        let formats = [format];
        let name = format!("{shader:?} pipeline {format:?}");
        let pipeline = Pipeline::graphics(
            &self.device,
            cache,
            &self.layout,
            &fullscreen_desc(self.vertex.raw, self.fragments[&shader].raw, &formats, &name),
        )?;
        let raw = pipeline.raw;
        self.pipelines.insert((shader, format), pipeline);
        Ok(raw)
    }

    /// Records the full-screen triangle of one post pass.
    pub fn record(
        &self,
        cmd: vk::CommandBuffer,
        pipeline: vk::Pipeline,
        set: vk::DescriptorSet,
        constants: &PostConstants,
        extent: vk::Extent2D,
    ) {
        record_fullscreen(
            &self.device.raw,
            cmd,
            pipeline,
            self.layout.raw,
            &[set],
            vk::ShaderStageFlags::FRAGMENT,
            bytemuck::bytes_of(constants),
            extent,
        );
    }
}
