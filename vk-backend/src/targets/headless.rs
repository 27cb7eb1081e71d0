//! An offscreen colour target with readback: every pass can run with no window.

use super::ColorTarget;
use crate::context::Device;
use crate::error::VkResult;
use crate::readback::{read_image, ReadbackImage};
use crate::resources::{Image, ImageDesc};
use crate::sync::ImageAccess;
use ash::vk;
use std::sync::Arc;

/// An offscreen colour image that frames render into and the CPU reads back.
pub struct HeadlessTarget {
    /// The colour image.
    pub color: Image,
    /// How the image was last used (its layout between frames).
    pub access: ImageAccess,
}

impl HeadlessTarget {
    /// Creates a `width` x `height` target; `format` is RGBA8 (UNORM or SRGB), RGBA16F or RGBA32F.
    pub fn new(
        device: &Arc<Device>,
        width: u32,
        height: u32,
        format: vk::Format,
    ) -> VkResult<HeadlessTarget> {
        let color = Image::new(
            device,
            ImageDesc::color_target(width, height, format).name(format!("headless target {width}x{height}")),
        )?;
        Ok(HeadlessTarget { color, access: ImageAccess::Undefined })
    }

    /// The image as a render target.
    pub fn target(&self) -> ColorTarget {
        ColorTarget {
            image: self.color.raw,
            view: self.color.view,
            format: self.color.desc.format,
            extent: self.color.extent(),
        }
    }

    /// This frame's target for [`crate::renderer::Renderer::render`]: from the image's last
    /// use, left ready for readback. Call [`HeadlessTarget::rendered`] after rendering.
    pub fn frame_target(&self) -> super::FrameTarget {
        super::FrameTarget {
            color: self.target(),
            before: self.access,
            after: ImageAccess::TransferSrc,
            wait: None,
            signal: None,
            window: None,
        }
    }

    /// An 8-bit sRGB target of `width` x `height` (what the editor's viewport samples).
    pub fn srgb(device: &Arc<Device>, width: u32, height: u32) -> VkResult<HeadlessTarget> {
        HeadlessTarget::new(device, width, height, vk::Format::R8G8B8A8_SRGB)
    }

    /// Records that a frame rendered into the image (it is now ready for readback).
    pub fn rendered(&mut self) {
        self.access = ImageAccess::TransferSrc;
    }

    /// Copies the image to the CPU once all submitted work is done.
    pub fn read(&mut self, device: &Arc<Device>) -> VkResult<ReadbackImage> {
        device.wait_idle()?;
        let image = read_image(device, &self.color, self.access)?;
        self.access = ImageAccess::TransferSrc;
        Ok(image)
    }
}
