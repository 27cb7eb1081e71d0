//! GPU resources described by `*Desc` values: buffers, images, samplers.

mod buffer;
mod image;
mod sampler;

pub use buffer::{Buffer, BufferDesc, MemoryLocation};
pub use image::{format_aspect, full_range, Image, ImageDesc, MemoryBlock, UnboundImage};
pub use sampler::{Sampler, SamplerDesc};
