//! Box-filtered mip chains, averaging sRGB colour in linear light.

use super::ColorSpace;
use std::sync::OnceLock;

/// sRGB byte to linear [0, 1], and the linear values halfway between
/// consecutive sRGB bytes. Encoding is then a binary search over the
/// midpoints, which rounds exactly like `round(encode(x) * 255)` without a
/// `powf` per channel.
struct SrgbTables {
    decode: [f32; 256],
    midpoints: [f32; 255],
}

fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

fn tables() -> &'static SrgbTables {
    static TABLES: OnceLock<SrgbTables> = OnceLock::new();
    TABLES.get_or_init(|| SrgbTables {
        decode: std::array::from_fn(|i| srgb_to_linear(i as f32 / 255.0)),
        midpoints: std::array::from_fn(|i| srgb_to_linear((i as f32 + 0.5) / 255.0)),
    })
}

/// The sRGB byte whose value is nearest to linear `x`.
fn encode_srgb(t: &SrgbTables, x: f32) -> u8 {
    t.midpoints.partition_point(|&m| m < x) as u8
}

/// The chain from `pixels` (level 0, `width` x `height` RGBA8) down to 1x1.
pub(super) fn build_chain(pixels: Vec<u8>, width: u32, height: u32, color_space: ColorSpace) -> Vec<Vec<u8>> {
    let levels = 32 - width.max(height).max(1).leading_zeros();
    let mut chain = Vec::with_capacity(levels as usize);
    chain.push(pixels);
    let (mut w, mut h) = (width.max(1) as usize, height.max(1) as usize);
    while w > 1 || h > 1 {
        let next = downsample(chain.last().map_or(&[][..], |v| v), w, h, color_space);
        chain.push(next);
        w = (w / 2).max(1);
        h = (h / 2).max(1);
    }
    chain
}

/// Halves a level with a 2x2 box filter. On an odd side the last row or
/// column is dropped; a side of 1 is averaged with itself.
fn downsample(src: &[u8], w: usize, h: usize, color_space: ColorSpace) -> Vec<u8> {
    let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
    let t = tables();
    let mut out = vec![0u8; nw * nh * 4];
    for y in 0..nh {
        let rows = [(2 * y).min(h - 1), (2 * y + 1).min(h - 1)];
        for x in 0..nw {
            let cols = [(2 * x).min(w - 1), (2 * x + 1).min(w - 1)];
            let texel = |r: usize, c: usize, ch: usize| src.get((r * w + c) * 4 + ch).copied().unwrap_or(0);
            for ch in 0..4 {
                let dst = &mut out[(y * nw + x) * 4 + ch];
                if color_space == ColorSpace::Srgb && ch < 3 {
                    let sum: f32 =
                        rows.iter().flat_map(|&r| cols.map(|c| t.decode[texel(r, c, ch) as usize])).sum();
                    *dst = encode_srgb(t, sum * 0.25);
                } else {
                    let sum: u32 = rows.iter().flat_map(|&r| cols.map(|c| texel(r, c, ch) as u32)).sum();
                    *dst = ((sum + 2) / 4) as u8;
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_encode_inverts_decode_for_every_byte() {
        let t = tables();
        for b in 0..=255u8 {
            assert_eq!(encode_srgb(t, t.decode[b as usize]), b);
        }
        assert_eq!(encode_srgb(t, -1.0), 0);
        assert_eq!(encode_srgb(t, 2.0), 255);
    }

    #[test]
    fn srgb_encode_rounds_like_the_formula() {
        let t = tables();
        for i in 0..=1000 {
            let x = i as f32 / 1000.0;
            let encoded = if x <= 0.0031308 { x * 12.92 } else { 1.055 * x.powf(1.0 / 2.4) - 0.055 };
            let expected = (encoded * 255.0).round() as i32;
            assert!((encode_srgb(t, x) as i32 - expected).abs() <= 1, "x={x}");
        }
    }

    #[test]
    fn srgb_colour_is_averaged_in_linear_light() {
        let pixels = [[0u8, 0, 0, 0], [255; 4], [255; 4], [255; 4]].concat();
        let chain = build_chain(pixels.clone(), 2, 2, ColorSpace::Srgb);
        // Linear 0.75 is sRGB 225, not the naive 191; alpha averages plainly.
        assert_eq!(chain[1], vec![225, 225, 225, 191]);
        let linear = build_chain(pixels, 2, 2, ColorSpace::Linear);
        assert_eq!(linear[1], vec![191, 191, 191, 191]);
    }

    #[test]
    fn chain_of_non_square_image_ends_at_one_by_one() {
        let chain = build_chain(vec![7; 5 * 3 * 4], 5, 3, ColorSpace::Linear);
        let sizes: Vec<usize> = chain.iter().map(Vec::len).collect();
        assert_eq!(sizes, vec![5 * 3 * 4, 2 * 4, 4]);
        assert!(chain.iter().all(|level| level.iter().all(|&b| b == 7)));
    }
}
