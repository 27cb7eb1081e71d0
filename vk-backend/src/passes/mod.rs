//! The passes: pipelines and layouts per pass kind, and how each records a display-list chunk.

pub mod deferred;
pub mod forward;
pub mod post;
pub mod shadow;

pub use deferred::DeferredLighting;
pub use forward::ForwardPass;
pub use post::{PostPass, PostShader};
pub use shadow::ShadowPass;

use ash::vk;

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
