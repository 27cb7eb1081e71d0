//! The light-culling pass (light_cull.comp): one workgroup per screen tile lists the point and
//! spot lights of each of the tile's clusters, recorded in the frame's primary before the passes
//! that shade.

use crate::context::Device;
use crate::error::VkResult;
use crate::pipelines::{DescriptorSetLayout, Pipeline, PipelineCache, PipelineLayout};
use crate::shaders::ShaderLibrary;
use ash::vk;
use coal_engine::plan::ClusterGrid;
use std::sync::Arc;

/// What one dispatch culls: light_cull.comp's push constants.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct CullConstants {
    /// Tiles across, tiles down, depth slices, spheres.
    pub dims: [u32; 4],
    /// Capacity of the index list, the first point or spot light's index among the lights, and
    /// how many of the spheres (the first) belong to lights with a shadow view.
    pub limits: [u32; 4],
    /// The grid's depth slicing.
    pub depth: [f32; 4],
    /// The view's half extent, orthographic flag.
    pub view: [f32; 4],
}

impl CullConstants {
    /// The constants of `grid` for `spheres` point and spot lights, the first at light index
    /// `first`, into an index list of `capacity` entries.
    pub fn new(grid: &ClusterGrid, spheres: u32, first: u32, capacity: u32) -> CullConstants {
        let [x, y, z] = grid.dims;
        CullConstants {
            dims: [x, y, z, spheres],
            limits: [capacity, first, 0, 0],
            depth: grid.depth_params(),
            view: grid.view_params(),
        }
    }
}

/// The culling pipeline and its layouts.
pub struct LightCull {
    /// Set 0: the spheres (binding 0, a `vec4` texel buffer), the grid (1) and the index list
    /// (2), storage buffers.
    pub set_layout: DescriptorSetLayout,
    layout: PipelineLayout,
    pipeline: Pipeline,
}

impl LightCull {
    /// Compiles light_cull.comp.
    pub fn new(device: &Arc<Device>, shaders: &ShaderLibrary, cache: &PipelineCache) -> VkResult<LightCull> {
        // The spheres are a texel buffer: every invocation reads them, and CPU devices gather
        // texels far faster than they load storage buffers (resources/texel_buffer.rs).
        let types = [
            vk::DescriptorType::UNIFORM_TEXEL_BUFFER,
            vk::DescriptorType::STORAGE_BUFFER,
            vk::DescriptorType::STORAGE_BUFFER,
        ];
        let bindings: Vec<_> = (types.iter().enumerate())
            .map(|(b, &ty)| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(b as u32)
                    .descriptor_type(ty)
                    .descriptor_count(1)
                    .stage_flags(vk::ShaderStageFlags::COMPUTE)
            })
            .collect();
        let set_layout = DescriptorSetLayout::new(device, &bindings, "light cull set layout")?;
        let size = std::mem::size_of::<CullConstants>() as u32;
        let push = [vk::PushConstantRange::default().stage_flags(vk::ShaderStageFlags::COMPUTE).size(size)];
        let layout = PipelineLayout::new(device, &[set_layout.raw], &push, "light cull pipeline layout")?;
        let module = shaders.module(device, "light_cull.comp", &[])?;
        let pipeline = Pipeline::compute(device, cache, &layout, module.raw, "light cull pipeline")?;
        Ok(LightCull { set_layout, layout, pipeline })
    }

    /// Records the dispatch, one workgroup per tile, over the buffers bound in `set`.
    pub fn record(
        &self,
        device: &Device,
        cmd: vk::CommandBuffer,
        set: vk::DescriptorSet,
        constants: &CullConstants,
    ) {
        let groups = [constants.dims[0], constants.dims[1], 1];
        super::dispatch(
            device,
            cmd,
            (self.pipeline.raw, self.layout.raw),
            set,
            bytemuck::bytes_of(constants),
            groups,
        );
    }
}
