//! The passes: pipelines and layouts per pass kind, and how each records a display-list chunk.

pub mod deferred;
pub mod finite;
pub mod forward;
pub mod frame_set;
pub mod light_cull;
pub mod post;
pub mod shadow;
pub mod ui;

pub use deferred::DeferredLighting;
pub use finite::FiniteCheck;
pub use forward::ForwardPass;
pub use light_cull::LightCull;
pub use post::{PostPass, PostShader};
pub use shadow::ShadowPass;
pub use ui::UiPass;

use ash::vk;

/// Records a compute dispatch of `groups` workgroups: binds `pipeline` of `layout`, set 0 and
/// the push `constants`. The caller records outside a rendering scope, with a set and constants
/// the layout declares.
pub(crate) fn dispatch(
    device: &crate::context::Device,
    cmd: vk::CommandBuffer,
    (pipeline, layout): (vk::Pipeline, vk::PipelineLayout),
    set: vk::DescriptorSet,
    constants: &[u8],
    groups: [u32; 3],
) {
    // SAFETY: `cmd` is recording outside a rendering scope; the pipeline, layout and set are
    // live and compatible, and the constants fit the layout's range (caller's contract).
    unsafe {
        device.raw.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, pipeline);
        device.raw.cmd_bind_descriptor_sets(cmd, vk::PipelineBindPoint::COMPUTE, layout, 0, &[set], &[]);
        device.raw.cmd_push_constants(cmd, layout, vk::ShaderStageFlags::COMPUTE, 0, constants);
        device.raw.cmd_dispatch(cmd, groups[0], groups[1], groups[2]);
    }
}

/// Sets a viewport and scissor covering `extent` (dynamic state is not inherited by secondary
/// command buffers, so every chunk sets it).
pub(crate) fn set_viewport(device: &ash::Device, cmd: vk::CommandBuffer, extent: vk::Extent2D) {
    // SAFETY: `cmd` is recording (caller's contract).
    unsafe {
        device.cmd_set_viewport(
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
        device.cmd_set_scissor(cmd, 0, &[vk::Rect2D { offset: vk::Offset2D::default(), extent }]);
    }
}

/// Sets which winding is front-facing: clockwise for a mirrored transform (its determinant is
/// negative, which reverses the winding of every triangle it draws), else counter-clockwise.
pub(crate) fn set_winding(device: &ash::Device, cmd: vk::CommandBuffer, mirrored: bool) {
    let face = if mirrored { vk::FrontFace::CLOCKWISE } else { vk::FrontFace::COUNTER_CLOCKWISE };
    // SAFETY: `cmd` is recording with a pipeline whose front face is dynamic (caller's contract).
    unsafe { device.cmd_set_front_face(cmd, face) };
}

/// A full-screen triangle pipeline: no vertex input, no depth, one colour attachment per format.
pub(crate) fn fullscreen_desc<'a>(
    vertex: vk::ShaderModule,
    fragment: vk::ShaderModule,
    color_formats: &'a [vk::Format],
    name: &'a str,
) -> crate::pipelines::GraphicsPipelineDesc<'a> {
    crate::pipelines::GraphicsPipelineDesc {
        vertex,
        fragment: Some(fragment),
        vertex_bindings: &[],
        vertex_attributes: &[],
        color_formats,
        depth_format: vk::Format::UNDEFINED,
        depth_compare: vk::CompareOp::ALWAYS,
        depth_write: false,
        depth_bias: false,
        blend: crate::pipelines::Blend::Replace,
        name,
    }
}

/// Records one full-screen triangle (shaders-glsl/fullscreen.vert): binds `pipeline`, `sets`
/// from set 0 and `push` at offset 0 for `stages`, covering `extent`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn record_fullscreen(
    device: &ash::Device,
    cmd: vk::CommandBuffer,
    pipeline: vk::Pipeline,
    layout: vk::PipelineLayout,
    sets: &[vk::DescriptorSet],
    stages: vk::ShaderStageFlags,
    push: &[u8],
    extent: vk::Extent2D,
) {
    // SAFETY: `cmd` is a secondary begun for the pass's colour format; the sets and push range
    // match `layout` and live for the frame (caller's contract).
    unsafe {
        device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, pipeline);
        device.cmd_set_cull_mode(cmd, vk::CullModeFlags::NONE);
        device.cmd_set_front_face(cmd, vk::FrontFace::COUNTER_CLOCKWISE);
        device.cmd_bind_descriptor_sets(cmd, vk::PipelineBindPoint::GRAPHICS, layout, 0, sets, &[]);
        device.cmd_push_constants(cmd, layout, stages, 0, push);
    }
    set_viewport(device, cmd, extent);
    // SAFETY: three vertices, generated in the vertex shader.
    unsafe { device.cmd_draw(cmd, 3, 1, 0, 0) };
}
