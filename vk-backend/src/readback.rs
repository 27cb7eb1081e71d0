//! Copies images to the CPU and converts their texels (RGBA8, RGBA16F, RGBA32F).

use crate::context::Device;
use crate::error::VkResult;
use crate::resources::{Buffer, BufferDesc, Image};
use crate::sync::{host_read_barrier, image_barrier, ImageAccess};
use ash::vk;
use std::sync::Arc;

/// Texels read back from an image, tightly packed, row by row from the top.
#[derive(Clone, Debug)]
pub struct ReadbackImage {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// The image's format.
    pub format: vk::Format,
    /// The raw texels.
    pub data: Vec<u8>,
}

/// Bytes per texel of the formats Coal reads back.
pub fn texel_size(format: vk::Format) -> Option<usize> {
    match format {
        vk::Format::R8G8B8A8_UNORM
        | vk::Format::R8G8B8A8_SRGB
        | vk::Format::B8G8R8A8_UNORM
        | vk::Format::B8G8R8A8_SRGB => Some(4),
        vk::Format::R16G16B16A16_SFLOAT => Some(8),
        vk::Format::R32G32B32A32_SFLOAT => Some(16),
        _ => None,
    }
}

/// The copy region of a whole single-mip, single-layer image of `aspect` and `width` x `height`
/// to or from a tightly packed buffer.
pub fn whole_image_region(aspect: vk::ImageAspectFlags, width: u32, height: u32) -> vk::BufferImageCopy {
    vk::BufferImageCopy::default()
        .image_subresource(vk::ImageSubresourceLayers {
            aspect_mask: aspect,
            mip_level: 0,
            base_array_layer: 0,
            layer_count: 1,
        })
        .image_extent(vk::Extent3D { width, height, depth: 1 })
}

/// Copies `image` (its first mip, colour, every subresource currently in `access`) into host
/// memory and leaves it in `TRANSFER_SRC_OPTIMAL`. Panics on formats with no readback conversion.
pub fn read_image(device: &Arc<Device>, image: &Image, access: ImageAccess) -> VkResult<ReadbackImage> {
    read_image_level(device, image, 0, access)
}

/// [`read_image`] of mip `level`.
pub fn read_image_level(
    device: &Arc<Device>,
    image: &Image,
    level: u32,
    access: ImageAccess,
) -> VkResult<ReadbackImage> {
    let desc = &image.desc;
    let texel = texel_size(desc.format).unwrap_or_else(|| panic!("no readback for {:?}", desc.format));
    let (width, height) = ((desc.width >> level).max(1), (desc.height >> level).max(1));
    let size = width as u64 * height as u64 * texel as u64;
    let buffer = Buffer::new(device, BufferDesc::readback(size).name(format!("{} readback", desc.name)))?;
    device.one_shot("readback", |cmd| {
        image_barrier(device, cmd, image, access, ImageAccess::TransferSrc);
        let mut region = whole_image_region(vk::ImageAspectFlags::COLOR, width, height);
        region.image_subresource.mip_level = level;
        // SAFETY: the image is in TRANSFER_SRC_OPTIMAL and the buffer holds every texel.
        unsafe {
            device.raw.cmd_copy_image_to_buffer(
                cmd,
                image.raw,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                buffer.raw,
                &[region],
            )
        };
        host_read_barrier(device, cmd, vk::PipelineStageFlags2::COPY, vk::AccessFlags2::TRANSFER_WRITE);
    })?;
    Ok(ReadbackImage { width, height, format: desc.format, data: buffer.mapped()[..size as usize].to_vec() })
}

impl ReadbackImage {
    /// Every texel as linear-or-stored RGBA floats: 8-bit formats give their stored value / 255
    /// (sRGB bytes stay encoded), half and float formats their exact values.
    pub fn to_f32(&self) -> Vec<[f32; 4]> {
        match self.format {
            vk::Format::R16G16B16A16_SFLOAT => self
                .data
                .chunks_exact(8)
                .map(|c| std::array::from_fn(|i| f16_to_f32(u16::from_le_bytes([c[2 * i], c[2 * i + 1]]))))
                .collect(),
            vk::Format::R32G32B32A32_SFLOAT => self
                .data
                .chunks_exact(16)
                .map(|c| {
                    std::array::from_fn(|i| {
                        f32::from_le_bytes([c[4 * i], c[4 * i + 1], c[4 * i + 2], c[4 * i + 3]])
                    })
                })
                .collect(),
            vk::Format::B8G8R8A8_UNORM | vk::Format::B8G8R8A8_SRGB => self
                .data
                .chunks_exact(4)
                .map(|c| [c[2] as f32 / 255.0, c[1] as f32 / 255.0, c[0] as f32 / 255.0, c[3] as f32 / 255.0])
                .collect(),
            _ => self.data.chunks_exact(4).map(|c| std::array::from_fn(|i| c[i] as f32 / 255.0)).collect(),
        }
    }

    /// RGBA8 bytes for a PNG: 8-bit formats as stored, float formats clamped and sRGB-encoded.
    pub fn to_rgba8(&self) -> Vec<u8> {
        match self.format {
            vk::Format::R8G8B8A8_UNORM | vk::Format::R8G8B8A8_SRGB => self.data.clone(),
            vk::Format::B8G8R8A8_UNORM | vk::Format::B8G8R8A8_SRGB => {
                self.data.chunks_exact(4).flat_map(|c| [c[2], c[1], c[0], c[3]]).collect()
            }
            _ => self
                .to_f32()
                .into_iter()
                .flat_map(|p| {
                    let enc = |v: f32| (linear_to_srgb(v) * 255.0 + 0.5) as u8;
                    [enc(p[0]), enc(p[1]), enc(p[2]), (p[3].clamp(0.0, 1.0) * 255.0 + 0.5) as u8]
                })
                .collect(),
        }
    }
}

/// The sRGB transfer function; NaN maps to 0 so it never reaches a PNG as garbage.
pub fn linear_to_srgb(v: f32) -> f32 {
    let v = if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
    if v <= 0.003_130_8 {
        v * 12.92
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// IEEE 754 binary16 to binary32, exact (subnormals, infinities and NaN included).
pub fn f16_to_f32(h: u16) -> f32 {
    let sign = ((h >> 15) as u32) << 31;
    let exp = ((h >> 10) & 0x1f) as u32;
    let mant = (h & 0x3ff) as u32;
    let bits = match exp {
        0 if mant == 0 => sign,
        0 => {
            // Subnormal: value = mant * 2^-24.
            let v = mant as f32 * (1.0 / 16_777_216.0);
            return if sign != 0 { -v } else { v };
        }
        0x1f => sign | 0x7f80_0000 | (mant << 13),
        _ => sign | ((exp + 112) << 23) | (mant << 13),
    };
    f32::from_bits(bits)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn half_conversion_is_exact_on_known_values() {
        assert_eq!(f16_to_f32(0x3c00), 1.0);
        assert_eq!(f16_to_f32(0xc000), -2.0);
        assert_eq!(f16_to_f32(0x3800), 0.5);
        assert_eq!(f16_to_f32(0x0001), 2f32.powi(-24));
        assert!(f16_to_f32(0x7c00).is_infinite());
        assert!(f16_to_f32(0x7e00).is_nan());
    }

    #[test]
    fn srgb_encoding_clamps_and_maps_nan_to_black() {
        assert_eq!(linear_to_srgb(f32::NAN), 0.0);
        assert!((linear_to_srgb(2.0) - 1.0).abs() < 1e-6);
        assert!((linear_to_srgb(0.5) - 0.7354).abs() < 1e-3);
    }
}
