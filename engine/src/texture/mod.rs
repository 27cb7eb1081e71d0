//! Decoded RGBA8 textures: their first level, the rest made on the GPU by the renderer (or on
//! the CPU with [`TextureData::with_cpu_mips`] where a device cannot blit them).

mod mips;
mod opacity;
pub mod sampling;

pub use opacity::with_opacity;

use crate::error::AssetError;
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// How texel values are to be interpreted by the sampler.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ColorSpace {
    /// sRGB-encoded colour (base colour, emissive); sampled with decoding.
    Srgb,
    /// Plain data (normals, roughness, metallic).
    Linear,
}

/// An RGBA8 image and its mips, ready to upload.
#[derive(Clone, Debug, PartialEq)]
pub struct TextureData {
    /// File name or a descriptive label.
    pub name: String,
    /// Width of mip 0 in texels, at least 1.
    pub width: u32,
    /// Height of mip 0 in texels, at least 1.
    pub height: u32,
    /// How the bytes are encoded.
    pub color_space: ColorSpace,
    /// RGBA8 rows, tightly packed; `mips[0]` is full size, each next level (when made on the
    /// CPU, see [`TextureData::with_cpu_mips`]) halves both sides (rounding down, at least 1)
    /// down to 1x1. Loaders give the first level only: the renderer blits the rest on the GPU.
    pub mips: Vec<Vec<u8>>,
}

impl TextureData {
    /// A texture of one level from tightly packed RGBA8 pixels. `None` when a side is zero or
    /// `pixels` has the wrong length.
    pub fn from_rgba8(
        name: impl Into<String>,
        width: u32,
        height: u32,
        color_space: ColorSpace,
        pixels: Vec<u8>,
    ) -> Option<TextureData> {
        let expected = (width as usize).checked_mul(height as usize)?.checked_mul(4)?;
        if width == 0 || height == 0 || pixels.len() != expected {
            return None;
        }
        Some(TextureData { name: name.into(), width, height, color_space, mips: vec![pixels] })
    }

    /// The texture with its whole chain made on the CPU (a box filter, sRGB averaged in linear
    /// light) from its first level: for devices that cannot blit mips of its format.
    pub fn with_cpu_mips(mut self) -> TextureData {
        if self.mips.len() == 1 {
            let level0 = std::mem::take(&mut self.mips[0]);
            self.mips = mips::build_chain(level0, self.width, self.height, self.color_space);
        }
        self
    }

    /// A 1x1 texture of one colour. It is [`ColorSpace::Linear`] so values
    /// such as the flat normal (128, 128, 255) pass through unchanged; for
    /// 0 and 255 both spaces agree.
    pub fn solid(rgba: [u8; 4]) -> TextureData {
        TextureData {
            name: format!("solid #{:02x}{:02x}{:02x}{:02x}", rgba[0], rgba[1], rgba[2], rgba[3]),
            width: 1,
            height: 1,
            color_space: ColorSpace::Linear,
            mips: vec![rgba.to_vec()],
        }
    }

    /// Size in texels of mip `level` (1x1 past the end of the chain).
    pub fn mip_extent(&self, level: usize) -> (u32, u32) {
        let shift = level.min(31) as u32;
        ((self.width >> shift).max(1), (self.height >> shift).max(1))
    }
}

/// Longest side of an image the loaders accept: the `maxImageDimension2D` of common devices
/// (lavapipe's included), so anything longer could not be uploaded anyway.
pub const MAX_IMAGE_SIDE: u32 = 16384;

/// Most texels in an image the loaders accept: an 8K x 4K equirectangular sky. This bounds
/// what a small hostile file can make them allocate (a PNG header may claim 100k x 100k
/// texels): the RGBA32F sky conversion of the largest image is 512 MiB.
pub const MAX_IMAGE_TEXELS: u64 = 8192 * 4096;

/// Decodes an image file of any supported format (sniffed from the content), with errors that
/// name the file. Only regular files are read.
pub fn decode_image(path: &Path) -> Result<image::DynamicImage, AssetError> {
    decode_image_bytes(&crate::asset_file::read_asset_file(path)?, path)
}

/// [`decode_image`] on a file's contents, already read; `path` names the file in errors.
///
/// Images larger than [`MAX_IMAGE_SIDE`] or [`MAX_IMAGE_TEXELS`] are refused from their
/// header, before any texel is allocated.
pub fn decode_image_bytes(bytes: &[u8], path: &Path) -> Result<image::DynamicImage, AssetError> {
    let image_error = |e: image::ImageError| match e {
        image::ImageError::IoError(source) => AssetError::Io { path: path.to_path_buf(), source },
        other => AssetError::Image { path: path.to_path_buf(), message: other.to_string() },
    };
    let decoder = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|source| AssetError::Io { path: path.to_path_buf(), source })?
        .into_decoder()
        .map_err(image_error)?;
    let (width, height) = image::ImageDecoder::dimensions(&decoder);
    if width.max(height) > MAX_IMAGE_SIDE || u64::from(width) * u64::from(height) > MAX_IMAGE_TEXELS {
        return Err(AssetError::Image {
            path: path.to_path_buf(),
            message: format!(
                "the image is {width}x{height} texels; the most accepted is {MAX_IMAGE_SIDE} per side \
                 and {MAX_IMAGE_TEXELS} in all"
            ),
        });
    }
    image::DynamicImage::from_decoder(decoder).map_err(image_error)
}

/// Decodes an image file (PNG, JPEG, HDR, TGA, BMP; format sniffed from the
/// content) to RGBA8 and builds its mips.
pub fn load_texture(path: &Path, color_space: ColorSpace) -> Result<TextureData, AssetError> {
    load_texture_bytes(&crate::asset_file::read_asset_file(path)?, path, color_space)
}

/// [`load_texture`] on a file's contents, already read; `path` names the file in errors and
/// its file name becomes the texture's name.
pub fn load_texture_bytes(
    bytes: &[u8],
    path: &Path,
    color_space: ColorSpace,
) -> Result<TextureData, AssetError> {
    let image = decode_image_bytes(bytes, path)?.into_rgba8();
    let (width, height) = image.dimensions();
    let name =
        path.file_name().map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().into_owned());
    TextureData::from_rgba8(name, width, height, color_space, image.into_raw()).ok_or_else(|| {
        AssetError::Image {
            path: path.to_path_buf(),
            message: format!("decoded to an unusable {width}x{height} image"),
        }
    })
}

/// Loads many textures on rayon's pool; results are in request order.
pub fn load_textures_parallel(requests: &[(PathBuf, ColorSpace)]) -> Vec<Result<TextureData, AssetError>> {
    // One file per task: files differ in size, and rayon's default halving would leave one
    // thread with the big ones.
    requests.par_iter().with_max_len(1).map(|(path, color_space)| load_texture(path, *color_space)).collect()
}

/// The texture to show when one fails to load: a 64x64 magenta/black
/// checker with 8x8-texel cells, impossible to mistake for real content.
pub fn fallback_texture() -> TextureData {
    const SIZE: u32 = 64;
    const CELL: u32 = 8;
    let pixels = (0..SIZE * SIZE)
        .flat_map(|i| {
            let (x, y) = (i % SIZE, i / SIZE);
            if (x / CELL + y / CELL) % 2 == 0 {
                [255, 0, 255, 255]
            } else {
                [0, 0, 0, 255]
            }
        })
        .collect();
    TextureData {
        name: "fallback checker".to_owned(),
        width: SIZE,
        height: SIZE,
        color_space: ColorSpace::Srgb,
        mips: vec![pixels],
    }
}

#[cfg(test)]
mod tests;
