//! The forward pass: every draw lit by the sun and a hemisphere ambient, into colour + depth.

use crate::context::Device;
use crate::error::VkResult;
use crate::pipelines::{DescriptorSetLayout, GraphicsPipelineDesc, Pipeline, PipelineCache, PipelineLayout};
use crate::renderer::GpuScene;
use crate::shaders::{ShaderLibrary, ShaderModule};
use crate::targets::DEPTH_FORMAT;
use ash::vk;
use coal_engine::frame::{FrameLight, FrameScene};
use coal_engine::mesh::Vertex;
use coal_engine::scene::LightKind;
use std::collections::HashMap;
use std::mem::offset_of;
use std::sync::Arc;

/// Lights the forward pass shades with at once (`MAX_LIGHTS` in common.glsl).
pub const MAX_LIGHTS: usize = 16;

/// One light as the shaders see it: `Light` in shaders-glsl/common.glsl.
#[repr(C)]
#[derive(Clone, Copy, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GpuLight {
    /// World position, range.
    pub position_range: [f32; 4],
    /// Unit travel direction, kind (0 directional, 1 point, 2 spot).
    pub direction_kind: [f32; 4],
    /// Colour times intensity.
    pub radiance: [f32; 4],
    /// cos(inner), cos(outer).
    pub cone: [f32; 4],
}

impl GpuLight {
    /// Packs a frame light.
    pub fn new(light: &FrameLight) -> GpuLight {
        let kind = match light.kind {
            LightKind::Directional => 0.0,
            LightKind::Point => 1.0,
            LightKind::Spot => 2.0,
        };
        // An infinite range (the sun) is stored as the largest float: the shader squares it.
        let range = if light.range.is_finite() { light.range.max(1e-3) } else { 1e18 };
        GpuLight {
            position_range: light.position.extend(range).into(),
            direction_kind: light.direction.normalize_or(glam::Vec3::NEG_Y).extend(kind).into(),
            radiance: light.radiance.extend(0.0).into(),
            cone: [light.cos_inner, light.cos_outer, 0.0, 0.0],
        }
    }
}

/// Per-frame uniforms (set 0, binding 0): `FrameUniforms` in shaders-glsl/common.glsl.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct FrameUniforms {
    /// World to clip.
    pub view_proj: [[f32; 4]; 4],
    /// Camera position (w unused).
    pub camera_pos: [f32; 4],
    /// Ambient from above.
    pub sky_ambient: [f32; 4],
    /// Ambient from below.
    pub ground_ambient: [f32; 4],
    /// x: lights in use.
    pub light_count: [u32; 4],
    /// The lights; entries past `light_count` are ignored.
    pub lights: [GpuLight; MAX_LIGHTS],
}

/// Per-draw push constants: `DrawConstants` in common.glsl (112 of the 128 bytes every
/// device guarantees).
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct DrawConstants {
    model: [[f32; 4]; 4],
    normal: [[f32; 4]; 3],
}

/// Pipelines, layouts and shaders of the forward pass.
pub struct ForwardPass {
    device: Arc<Device>,
    /// Layout of set 0 (frame uniforms).
    pub frame_layout: DescriptorSetLayout,
    /// Layout of set 1 (material texture and uniforms).
    pub material_layout: DescriptorSetLayout,
    layout: PipelineLayout,
    vertex: ShaderModule,
    fragment: ShaderModule,
    pipelines: HashMap<vk::Format, Pipeline>,
}

impl ForwardPass {
    /// Compiles the shaders and creates the layouts; pipelines are made per target format on
    /// first use.
    pub fn new(device: &Arc<Device>, shaders: &ShaderLibrary) -> VkResult<ForwardPass> {
        let frame_layout = DescriptorSetLayout::new(
            device,
            &[vk::DescriptorSetLayoutBinding::default()
                .binding(0)
                .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER)
                .descriptor_count(1)
                .stage_flags(vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT)],
            "forward frame set layout",
        )?;
        let material_layout = DescriptorSetLayout::new(
            device,
            &[
                vk::DescriptorSetLayoutBinding::default()
                    .binding(0)
                    .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                    .descriptor_count(1)
                    .stage_flags(vk::ShaderStageFlags::FRAGMENT),
                vk::DescriptorSetLayoutBinding::default()
                    .binding(1)
                    .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER)
                    .descriptor_count(1)
                    .stage_flags(vk::ShaderStageFlags::FRAGMENT),
            ],
            "forward material set layout",
        )?;
        let push = [vk::PushConstantRange {
            stage_flags: vk::ShaderStageFlags::VERTEX,
            offset: 0,
            size: std::mem::size_of::<DrawConstants>() as u32,
        }];
        let layout = PipelineLayout::new(
            device,
            &[frame_layout.raw, material_layout.raw],
            &push,
            "forward pipeline layout",
        )?;
        Ok(ForwardPass {
            device: device.clone(),
            frame_layout,
            material_layout,
            layout,
            vertex: shaders.module(device, "forward.vert", &[])?,
            fragment: shaders.module(device, "forward.frag", &[])?,
            pipelines: HashMap::new(),
        })
    }

    /// The pipeline for colour `format`, created through `cache` the first time.
    pub fn pipeline(&mut self, cache: &PipelineCache, format: vk::Format) -> VkResult<vk::Pipeline> {
        if let Some(p) = self.pipelines.get(&format) {
            return Ok(p.raw);
        }
        let bindings = [vk::VertexInputBindingDescription {
            binding: 0,
            stride: std::mem::size_of::<Vertex>() as u32,
            input_rate: vk::VertexInputRate::VERTEX,
        }];
        let attribute = |location, format, offset: usize| vk::VertexInputAttributeDescription {
            location,
            binding: 0,
            format,
            offset: offset as u32,
        };
        let attributes = [
            attribute(0, vk::Format::R32G32B32_SFLOAT, offset_of!(Vertex, position)),
            attribute(1, vk::Format::R32G32B32_SFLOAT, offset_of!(Vertex, normal)),
            attribute(2, vk::Format::R32G32_SFLOAT, offset_of!(Vertex, uv)),
            attribute(3, vk::Format::R32G32B32A32_SFLOAT, offset_of!(Vertex, tangent)),
        ];
        let formats = [format];
        let name = format!("forward pipeline {format:?}");
        let pipeline = Pipeline::graphics(
            &self.device,
            cache,
            &self.layout,
            &GraphicsPipelineDesc {
                vertex: self.vertex.raw,
                fragment: self.fragment.raw,
                vertex_bindings: &bindings,
                vertex_attributes: &attributes,
                color_formats: &formats,
                depth_format: DEPTH_FORMAT,
                // Reversed Z: nearer is larger.
                depth_compare: vk::CompareOp::GREATER_OR_EQUAL,
                depth_write: true,
                name: &name,
            },
        )?;
        let raw = pipeline.raw;
        self.pipelines.insert(format, pipeline);
        Ok(raw)
    }

    /// Records the draws of `scene`, sorted by material then mesh so each is bound once, inside
    /// a render pass instance begun by the caller.
    pub fn record(
        &self,
        cmd: vk::CommandBuffer,
        pipeline: vk::Pipeline,
        frame_set: vk::DescriptorSet,
        gpu: &GpuScene,
        scene: &FrameScene,
        extent: vk::Extent2D,
    ) {
        let d = &self.device.raw;
        let mut order: Vec<usize> = (0..scene.draws.len()).collect();
        order.sort_by_key(|&i| (scene.draws[i].material, scene.draws[i].mesh));
        // SAFETY: `cmd` is recording inside dynamic rendering with a colour format matching
        // `pipeline`; every buffer and set referenced belongs to `gpu`, which outlives the frame.
        unsafe {
            d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, pipeline);
            d.cmd_set_viewport(
                cmd,
                0,
                &[vk::Viewport {
                    x: 0.0,
                    y: 0.0,
                    width: extent.width as f32,
                    height: extent.height as f32,
                    min_depth: 0.0,
                    max_depth: 1.0,
                }],
            );
            d.cmd_set_scissor(cmd, 0, &[vk::Rect2D { offset: vk::Offset2D::default(), extent }]);
            d.cmd_set_cull_mode(cmd, vk::CullModeFlags::BACK);
            d.cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::GRAPHICS,
                self.layout.raw,
                0,
                &[frame_set],
                &[],
            );
            let (mut material, mut mesh, mut mirrored) = (None, None, None);
            for i in order {
                let draw = &scene.draws[i];
                let (Some(gpu_mesh), Some(&set)) =
                    (gpu.meshes.get(draw.mesh.0 as usize), gpu.material_sets.get(draw.material.0 as usize))
                else {
                    continue;
                };
                if gpu_mesh.index_count == 0 || !draw.world.is_finite() {
                    continue;
                }
                if material != Some(draw.material) {
                    d.cmd_bind_descriptor_sets(
                        cmd,
                        vk::PipelineBindPoint::GRAPHICS,
                        self.layout.raw,
                        1,
                        &[set],
                        &[],
                    );
                    material = Some(draw.material);
                }
                if mesh != Some(draw.mesh) {
                    d.cmd_bind_vertex_buffers(cmd, 0, &[gpu_mesh.vertices.raw], &[0]);
                    d.cmd_bind_index_buffer(cmd, gpu_mesh.indices.raw, 0, vk::IndexType::UINT32);
                    mesh = Some(draw.mesh);
                }
                // A mirrored transform reverses the on-screen winding of every triangle.
                let flip = draw.mirrored();
                if mirrored != Some(flip) {
                    d.cmd_set_front_face(
                        cmd,
                        if flip { vk::FrontFace::CLOCKWISE } else { vk::FrontFace::COUNTER_CLOCKWISE },
                    );
                    mirrored = Some(flip);
                }
                let n = draw.normal_matrix();
                let constants = DrawConstants {
                    model: draw.world.to_cols_array_2d(),
                    normal: [
                        n.x_axis.extend(0.0).into(),
                        n.y_axis.extend(0.0).into(),
                        n.z_axis.extend(0.0).into(),
                    ],
                };
                d.cmd_push_constants(
                    cmd,
                    self.layout.raw,
                    vk::ShaderStageFlags::VERTEX,
                    0,
                    bytemuck::bytes_of(&constants),
                );
                d.cmd_draw_indexed(cmd, gpu_mesh.index_count, 1, 0, 0, 0);
            }
        }
    }
}
