//! Shadow passes: depth only, from a light, with constant and slope-scaled depth bias; alpha-
//! masked materials through their alpha test.

use crate::context::Device;
use crate::error::VkResult;
use crate::gpu_scene::GpuScene;
use crate::instances::InstanceBinding;
use crate::pipelines::{GraphicsPipelineDesc, Pipeline, PipelineCache, PipelineLayout};
use crate::shaders::{ShaderLibrary, ShaderModule};
use crate::targets::DEPTH_FORMAT;
use ash::vk;
use coal_engine::display_list::{Chunk, DisplayList, DrawCommand, PipelineKey};
use coal_engine::mesh::Vertex;
use coal_engine::plan::{ShadowFace, ShadowView};
use std::mem::offset_of;
use std::sync::Arc;

/// The depth-only pipelines of every shadow map: plain, and through the alpha test of
/// alpha-masked materials.
pub struct ShadowPass {
    device: Arc<Device>,
    /// Set 0 the instances, set 1 a material (used by the masked pipeline only), one push
    /// constant block: one layout for both, so a switch between them keeps what is bound.
    layout: PipelineLayout,
    _shaders: [ShaderModule; 3],
    pipeline: Pipeline,
    masked: Pipeline,
}

/// A vertex attribute of binding 0 (the mesh's [`Vertex`]).
fn attribute(location: u32, format: vk::Format, offset: usize) -> vk::VertexInputAttributeDescription {
    vk::VertexInputAttributeDescription { location, binding: 0, format, offset: offset as u32 }
}

/// A depth-only pipeline of `layout` (standard depth: cleared to 1, LESS_OR_EQUAL, biased).
fn depth_pipeline(
    device: &Arc<Device>,
    cache: &PipelineCache,
    layout: &PipelineLayout,
    (vertex, fragment): (vk::ShaderModule, Option<vk::ShaderModule>),
    attributes: &[vk::VertexInputAttributeDescription],
    name: &str,
) -> VkResult<Pipeline> {
    let bindings = [vk::VertexInputBindingDescription {
        binding: 0,
        stride: std::mem::size_of::<Vertex>() as u32,
        input_rate: vk::VertexInputRate::VERTEX,
    }];
    Pipeline::graphics(
        device,
        cache,
        layout,
        &GraphicsPipelineDesc {
            vertex,
            fragment,
            vertex_bindings: &bindings,
            vertex_attributes: attributes,
            color_formats: &[],
            depth_format: DEPTH_FORMAT,
            depth_compare: vk::CompareOp::LESS_OR_EQUAL,
            depth_write: true,
            depth_bias: true,
            blend: crate::pipelines::Blend::Replace,
            name,
        },
    )
}

impl ShadowPass {
    /// Compiles the shaders and creates both pipelines; set 0 is the frame's instance set, of
    /// `instance_layout`, and set 1 a material set of `material_layout`.
    pub fn new(
        device: &Arc<Device>,
        shaders: &ShaderLibrary,
        cache: &PipelineCache,
        (instance_layout, material_layout): (vk::DescriptorSetLayout, vk::DescriptorSetLayout),
    ) -> VkResult<ShadowPass> {
        // The face's clip-from-world, once per chunk: the instances bring their world matrices.
        let push = [vk::PushConstantRange { stage_flags: vk::ShaderStageFlags::VERTEX, offset: 0, size: 64 }];
        let layout = PipelineLayout::new(
            device,
            &[instance_layout, material_layout],
            &push,
            "shadow pipeline layout",
        )?;
        let vertex = shaders.module(device, "shadow.vert", &[])?;
        let masked_vertex = shaders.module(device, "shadow_masked.vert", &[])?;
        let masked_fragment = shaders.module(device, "shadow_masked.frag", &[])?;
        let position = attribute(0, vk::Format::R32G32B32_SFLOAT, offset_of!(Vertex, position));
        let pipeline =
            depth_pipeline(device, cache, &layout, (vertex.raw, None), &[position], "shadow pipeline")?;
        let masked_attributes = [
            position,
            attribute(2, vk::Format::R32G32_SFLOAT, offset_of!(Vertex, uv)),
            attribute(4, vk::Format::R32G32_SFLOAT, offset_of!(Vertex, uv1)),
            attribute(5, vk::Format::R16G16B16A16_UNORM, offset_of!(Vertex, color)),
        ];
        let masked = depth_pipeline(
            device,
            cache,
            &layout,
            (masked_vertex.raw, Some(masked_fragment.raw)),
            &masked_attributes,
            "masked shadow pipeline",
        )?;
        Ok(ShadowPass {
            device: device.clone(),
            layout,
            _shaders: [vertex, masked_vertex, masked_fragment],
            pipeline,
            masked,
        })
    }

    /// Records one chunk of a shadow map's display list, whose instances are at `instances`.
    #[allow(clippy::too_many_arguments)]
    pub fn record_chunk(
        &self,
        cmd: vk::CommandBuffer,
        gpu: &GpuScene,
        view: &ShadowView,
        face: &ShadowFace,
        instances: InstanceBinding,
        list: &DisplayList,
        chunk: &Chunk,
    ) {
        let d = &self.device.raw;
        let bind_pipeline = |key: PipelineKey| {
            let pipeline = if key == PipelineKey::ShadowMasked { self.masked.raw } else { self.pipeline.raw };
            // SAFETY: both pipelines share `self.layout`, so what is bound stays valid.
            unsafe { d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, pipeline) };
        };
        let bind_material = |material| {
            gpu.bind_material(d, cmd, self.layout.raw, material);
        };
        bind_pipeline(chunk.initial.pipeline.unwrap_or(PipelineKey::ShadowDepth));
        // SAFETY: `cmd` is a secondary command buffer begun for a depth-only rendering.
        unsafe {
            // Both faces by default: thin geometry (the ground, a leaf) must cast, and the bias
            // below keeps lit faces free of acne. Culling front faces (a per-light option) moves
            // the stored depth to the back of closed casters, where acne cannot show.
            let cull = if view.cull_front_faces { vk::CullModeFlags::FRONT } else { vk::CullModeFlags::NONE };
            d.cmd_set_cull_mode(cmd, cull);
            // Slope-scaled bias grows as the surface turns edge-on to the light, which is where
            // acne appears; the clamp keeps grazing surfaces from detaching their shadows.
            d.cmd_set_depth_bias(cmd, view.constant_bias, 0.01, view.slope_bias);
            d.cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::GRAPHICS,
                self.layout.raw,
                0,
                &[instances.set],
                &[],
            );
            // SAFETY: 64 bytes of vertex push constants, as declared.
            d.cmd_push_constants(
                cmd,
                self.layout.raw,
                vk::ShaderStageFlags::VERTEX,
                0,
                bytemuck::bytes_of(&face.clip_from_world),
            );
        }
        // The face's tile: a cube face renders into its part of the atlas only.
        let [x, y, width, height] = face.viewport;
        // SAFETY: dynamic viewport and scissor state of the bound pipeline.
        unsafe {
            d.cmd_set_viewport(
                cmd,
                0,
                &[vk::Viewport {
                    x: x as f32,
                    y: y as f32,
                    width: width as f32,
                    height: height as f32,
                    min_depth: 0.0,
                    max_depth: 1.0,
                }],
            );
            let rect = vk::Rect2D {
                offset: vk::Offset2D { x: x as i32, y: y as i32 },
                extent: vk::Extent2D { width, height },
            };
            d.cmd_set_scissor(cmd, 0, &[rect]);
        }
        let bind_mesh = |mesh| gpu.bind_mesh(d, cmd, mesh);
        // Which faces are front matters when the light culls them (`cull_front_faces`). A light's
        // projection keeps clip y up (the camera's flips it, see `camera`), which reverses every
        // triangle's winding in the map: an unmirrored front face is clockwise here.
        let set_winding = |mirrored: bool| super::set_winding(d, cmd, !mirrored);
        set_winding(chunk.initial.mirrored.unwrap_or(false));
        let mut mesh = chunk.initial.mesh;
        if let Some(m) = mesh {
            bind_mesh(m);
        }
        if let Some(m) = chunk.initial.material {
            bind_material(m);
        }
        for command in &list.commands[chunk.commands.clone()] {
            match *command {
                DrawCommand::BindPipeline(key) => bind_pipeline(key),
                DrawCommand::BindMaterial(m) => bind_material(m),
                DrawCommand::BindMesh(m) => {
                    bind_mesh(m);
                    mesh = Some(m);
                }
                DrawCommand::SetMirrored(m) => set_winding(m),
                DrawCommand::DrawInstanced { first, count } => {
                    let Some(gpu_mesh) = gpu.drawable(mesh) else { continue };
                    // SAFETY: the mesh's buffers and the instance set are bound; the group's
                    // instances lie inside the draws buffer written for this list.
                    unsafe {
                        d.cmd_draw_indexed(cmd, gpu_mesh.index_count, count, 0, 0, instances.first + first)
                    };
                }
                _ => {}
            }
        }
    }
}
