//! GPU resources described by `*Desc` values: buffers, texel buffers, images, samplers.

mod buffer;
mod image;
mod sampler;
mod texel_buffer;

pub use buffer::{Buffer, BufferDesc, MemoryLocation};
pub use image::{
    format_aspect, full_range, record_level_copies, record_mip_blits, Image, ImageDesc, MemoryBlock,
    UnboundImage,
};
pub use sampler::{Sampler, SamplerDesc};
pub use texel_buffer::TexelBuffer;
