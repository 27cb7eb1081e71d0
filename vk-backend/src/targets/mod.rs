//! Where frames go: an offscreen image (headless) or a window's swapchain.

mod exercise;
mod headless;
mod retired;
mod swapchain;

pub use exercise::{resize_before_present, Exercise, ExerciseScript, ExerciseStep, WindowChange};
pub use headless::HeadlessTarget;
pub use swapchain::{create_window_device, AcquiredImage, Surface, Swapchain, SwapchainDesc, WindowDevice};

use crate::sync::ImageAccess;
use ash::vk;

/// The colour image a frame renders into, whatever owns it.
#[derive(Clone, Copy, Debug)]
pub struct ColorTarget {
    /// The image.
    pub image: vk::Image,
    /// A view of its single mip and layer.
    pub view: vk::ImageView,
    /// Its format.
    pub format: vk::Format,
    /// Its size.
    pub extent: vk::Extent2D,
}

/// Where one frame goes and how it is synchronised with its surroundings.
#[derive(Clone, Copy, Debug)]
pub struct FrameTarget {
    /// The colour image.
    pub color: ColorTarget,
    /// How the image was used before this frame.
    pub before: ImageAccess,
    /// How it is used after: `TransferSrc` (readback) or `Present`.
    pub after: ImageAccess,
    /// A binary semaphore to wait on before writing colour (a swapchain acquire).
    pub wait: Option<vk::Semaphore>,
    /// A binary semaphore to signal when done (for presentation).
    pub signal: Option<vk::Semaphore>,
    /// A window image just acquired, when the frame draws its UI onto one over `color` (the
    /// editor): then the frame presents this image, and `color` is the viewport it samples.
    pub window: Option<ColorTarget>,
}

/// The depth format of every target: universally supported, and reversed Z needs float depth
/// for its precision to be spread evenly.
pub const DEPTH_FORMAT: vk::Format = vk::Format::D32_SFLOAT;

/// The single-mip, single-layer colour range.
pub const COLOR_RANGE: vk::ImageSubresourceRange = vk::ImageSubresourceRange {
    aspect_mask: vk::ImageAspectFlags::COLOR,
    base_mip_level: 0,
    level_count: 1,
    base_array_layer: 0,
    layer_count: 1,
};
