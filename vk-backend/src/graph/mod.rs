//! Executing coal-engine's compiled render graph: mapping its formats and accesses to Vulkan,
//! and the transient images each frame slot keeps between frames.

pub mod barriers;
mod transients;

pub use transients::{TransientImages, TransientMemory};

use crate::sync::ImageAccess;
use ash::vk;
use coal_engine::graph::{Access, Format};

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
        Access::Uniform | Access::Indirect | Access::VertexInput => ImageAccess::SampledShaders,
    }
}
