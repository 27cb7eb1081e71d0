//! Texture mips made on the device (`Image::with_generated_mips`: a linear blit per level)
//! against the CPU box filter they replaced, level by level, under validation: sRGB averaged in
//! linear light, linear data as it is, odd sides included.

mod common;

use coal_engine::texture::{ColorSpace, TextureData};
use coal_vk::readback::read_image_level;
use coal_vk::resources::{Image, ImageDesc};
use coal_vk::sync::ImageAccess;
use coal_vk::vk;

/// A deterministic pattern with detail at every scale (stripes, a gradient, noise).
fn pattern(width: u32, height: u32) -> Vec<u8> {
    let mut seed = 0x2545_f491_u32;
    let mut noise = move || {
        seed ^= seed << 13;
        seed ^= seed >> 17;
        seed ^= seed << 5;
        (seed >> 24) as u8
    };
    (0..width * height)
        .flat_map(|i| {
            let (x, y) = (i % width, i / width);
            [if (x / 2) % 2 == 0 { 255 } else { 0 }, (y * 255 / height.max(1)) as u8, noise(), 255]
        })
        .collect()
}

/// Each channel's mean over the texels, in linear light for sRGB colour (what filtering keeps),
/// scaled to 0..255.
fn channel_means(texels: &[u8], space: ColorSpace) -> [f64; 4] {
    let n = (texels.len() / 4).max(1) as f64;
    let decode = |c: usize, v: u8| {
        let x = f64::from(v) / 255.0;
        let linear = if space == ColorSpace::Linear || c == 3 {
            x
        } else if x <= 0.04045 {
            x / 12.92
        } else {
            ((x + 0.055) / 1.055).powf(2.4)
        };
        linear * 255.0
    };
    std::array::from_fn(|c| texels.iter().skip(c).step_by(4).map(|&v| decode(c, v)).sum::<f64>() / n)
}

/// Mean and largest absolute channel difference.
fn differences(a: &[u8], b: &[u8]) -> (f64, u8) {
    let diffs: Vec<u8> = a.iter().zip(b).map(|(x, y)| x.abs_diff(*y)).collect();
    (
        diffs.iter().map(|&d| f64::from(d)).sum::<f64>() / diffs.len() as f64,
        diffs.iter().copied().max().unwrap_or(0),
    )
}

#[test]
fn blitted_mips_match_the_cpu_box_filter_level_by_level() {
    let (device, log, _) = common::validated_compute_device();
    for (width, height, space) in
        [(64, 32, ColorSpace::Srgb), (64, 32, ColorSpace::Linear), (37, 20, ColorSpace::Srgb)]
    {
        let format = match space {
            ColorSpace::Srgb => vk::Format::R8G8B8A8_SRGB,
            ColorSpace::Linear => vk::Format::R8G8B8A8_UNORM,
        };
        assert!(Image::can_blit_mips(&device, format), "{format:?}: lavapipe blits it");
        let texture =
            TextureData::from_rgba8("pattern", width, height, space, pattern(width, height)).unwrap();
        let cpu = texture.clone().with_cpu_mips();
        let image = Image::with_generated_mips(
            &device,
            ImageDesc::texture(width, height, format, 1),
            &texture.mips[0],
        )
        .expect("upload");
        assert_eq!(image.desc.mip_levels as usize, cpu.mips.len());
        for (level, expected) in cpu.mips.iter().enumerate() {
            // The first read leaves the whole image in TRANSFER_SRC.
            let access = if level == 0 { ImageAccess::SampledFragment } else { ImageAccess::TransferSrc };
            let gpu = read_image_level(&device, &image, level as u32, access).expect("read");
            let what = format!("{width}x{height} {space:?} level {level}");
            if width % 2 == 0 && height >> level.min(5) > 0 && level < 5 {
                // Even sides: the same 2x2 average, up to rounding.
                let (mean, max) = differences(&gpu.data, expected);
                assert!(mean <= 0.6 && max <= 2, "{what}: mean {mean:.2}, max {max}");
            } else {
                // Odd sides: the CPU filter drops the last row or column (so its small levels
                // drift darker or lighter), the blit's taps cover the whole level above. Judged
                // by the light each level keeps of the first: the blit's within 8 of 255.
                let (a, b) = (channel_means(&gpu.data, space), channel_means(&texture.mips[0], space));
                let off = a.iter().zip(&b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
                assert!(off <= 8.0, "{what}: channel means {a:?}, the first level's {b:?}");
            }
        }
    }
    common::assert_clean(&log);
}
