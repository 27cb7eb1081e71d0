//! Executing coal-engine's compiled render graph: mapping its formats and accesses to Vulkan,
//! and the transient images each frame slot keeps between frames.

pub mod barriers;

use crate::context::Device;
use crate::error::VkResult;
use crate::resources::{Image, ImageDesc};
use crate::sync::ImageAccess;
use ash::vk;
use coal_engine::graph::{Access, Format};
use std::collections::HashMap;
use std::sync::Arc;

/// The Vulkan format of a graph format.
pub fn map_format(format: Format) -> vk::Format {
    match format {
        Format::Rgba8Srgb => vk::Format::R8G8B8A8_SRGB,
        Format::Rgba8Unorm => vk::Format::R8G8B8A8_UNORM,
        Format::Bgra8Srgb => vk::Format::B8G8R8A8_SRGB,
        Format::Rgba16Float => vk::Format::R16G16B16A16_SFLOAT,
        Format::Rgba32Float => vk::Format::R32G32B32A32_SFLOAT,
        Format::R32Float => vk::Format::R32_SFLOAT,
        Format::Rg16Float => vk::Format::R16G16_SFLOAT,
        Format::Depth32Float => vk::Format::D32_SFLOAT,
    }
}

/// The graph format closest to a target's Vulkan format (for declaring the output).
pub fn unmap_format(format: vk::Format) -> Format {
    match format {
        vk::Format::R8G8B8A8_UNORM => Format::Rgba8Unorm,
        vk::Format::B8G8R8A8_SRGB | vk::Format::B8G8R8A8_UNORM => Format::Bgra8Srgb,
        vk::Format::R16G16B16A16_SFLOAT => Format::Rgba16Float,
        vk::Format::R32G32B32A32_SFLOAT => Format::Rgba32Float,
        _ => Format::Rgba8Srgb,
    }
}

/// The image access (layout, stages, access mask) of a graph access.
pub fn map_access(access: Access) -> ImageAccess {
    match access {
        Access::ColorAttachment => ImageAccess::ColorAttachment,
        Access::DepthAttachment => ImageAccess::DepthAttachment,
        Access::DepthSampled => ImageAccess::DepthSampledFragment,
        Access::Sampled => ImageAccess::SampledFragment,
        // Readback: the copy happens after the frame, from TRANSFER_SRC.
        Access::TransferSrc | Access::HostRead => ImageAccess::TransferSrc,
        Access::TransferDst => ImageAccess::TransferDst,
        Access::Present => ImageAccess::Present,
        Access::StorageRead | Access::StorageWrite => ImageAccess::StorageCompute,
        // Buffer-only accesses: the graph rejects them on images.
        Access::Uniform | Access::Indirect => ImageAccess::SampledShaders,
    }
}

/// Identity of a transient image across frames: same name, size and format, same image.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
struct TransientKey {
    name: String,
    width: u32,
    height: u32,
    format: vk::Format,
}

/// The transient images of one frame slot: created on first use, reused while their
/// description is unchanged, released (deferred) when a frame no longer needs them.
///
/// Each frame slot has its own set, so frame N+1 never writes an image frame N still reads.
#[derive(Default)]
pub struct TransientImages {
    images: HashMap<TransientKey, Image>,
    used: Vec<TransientKey>,
}

impl TransientImages {
    /// Starts a frame: nothing is marked used yet.
    pub fn begin(&mut self) {
        self.used.clear();
    }

    /// The image for a graph image of `desc` at output size `output`.
    pub fn get(
        &mut self,
        device: &Arc<Device>,
        desc: &coal_engine::graph::ImageDesc,
        output: (u32, u32),
        slot: usize,
    ) -> VkResult<(vk::Image, vk::ImageView, vk::Extent2D)> {
        let (width, height) = desc.size.resolve(output);
        let format = map_format(desc.format);
        let key = TransientKey { name: desc.name.clone(), width, height, format };
        if !self.images.contains_key(&key) {
            let vk_desc = if desc.format.is_depth() {
                let mut d = ImageDesc::depth(width, height, format);
                // TRANSFER_SRC: the editor's shadow-map viewer reads shadow maps back.
                d.usage |= vk::ImageUsageFlags::TRANSFER_SRC;
                d
            } else {
                let mut d = ImageDesc::color_target(width, height, format);
                // TRANSFER_SRC: `coal render --check-finite` reads every pass's output back.
                d.usage = vk::ImageUsageFlags::COLOR_ATTACHMENT
                    | vk::ImageUsageFlags::SAMPLED
                    | vk::ImageUsageFlags::TRANSFER_SRC;
                d
            };
            let image = Image::new(device, vk_desc.name(format!("{} (slot {slot})", desc.name)))?;
            self.images.insert(key.clone(), image);
        }
        let image = &self.images[&key];
        self.used.push(key);
        Ok((image.raw, image.view, image.extent()))
    }

    /// The image a graph image of `desc` resolved to at output size `output`, if it exists.
    pub fn find(&self, desc: &coal_engine::graph::ImageDesc, output: (u32, u32)) -> Option<&Image> {
        let (width, height) = desc.size.resolve(output);
        let key = TransientKey { name: desc.name.clone(), width, height, format: map_format(desc.format) };
        self.images.get(&key)
    }

    /// Ends a frame: images it did not use are dropped (their destruction waits for the device).
    pub fn end(&mut self) {
        let used = std::mem::take(&mut self.used);
        self.images.retain(|k, _| used.contains(k));
        self.used = used;
    }

    /// Bytes of device memory the images hold (estimated from their sizes and formats).
    pub fn bytes(&self) -> u64 {
        self.images
            .keys()
            .map(|k| {
                let texel = match k.format {
                    vk::Format::R16G16B16A16_SFLOAT => 8,
                    vk::Format::R32G32B32A32_SFLOAT => 16,
                    _ => 4,
                };
                k.width as u64 * k.height as u64 * texel
            })
            .sum()
    }
}
