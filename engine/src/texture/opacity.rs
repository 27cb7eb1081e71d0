//! MTL `map_d`: an opacity texture folded into the base colour texture's alpha, so masked OBJ
//! materials take the same path as glTF's (one texture, alpha in its fourth channel).

use super::{ColorSpace, TextureData};

/// The mask's opacity at each of its texels: its alpha where it has one (an exporter that
/// names the RGBA diffuse texture again), else its first channel (a grey mask).
fn opacity_channel(mask: &TextureData) -> impl Fn(usize) -> u8 + '_ {
    let texels = &mask.mips[0];
    let has_alpha = texels.chunks_exact(4).any(|t| t[3] != 255);
    move |i| texels.get(4 * i + if has_alpha { 3 } else { 0 }).copied().unwrap_or(255)
}

/// `base` (or white, when the material has no colour texture) with its alpha replaced by
/// `mask`'s opacity, the mask resampled to the base's size by the nearest texel (one level).
pub fn with_opacity(base: Option<&TextureData>, mask: &TextureData) -> TextureData {
    let (width, height) = base.map_or((mask.width, mask.height), |b| (b.width, b.height));
    let mut pixels = match base {
        Some(b) => b.mips[0].clone(),
        None => vec![255; width as usize * height as usize * 4],
    };
    let opacity = opacity_channel(mask);
    for y in 0..height as usize {
        let my = (y * mask.height as usize / height as usize).min(mask.height as usize - 1);
        for x in 0..width as usize {
            let mx = (x * mask.width as usize / width as usize).min(mask.width as usize - 1);
            pixels[4 * (y * width as usize + x) + 3] = opacity(my * mask.width as usize + mx);
        }
    }
    let name = match base {
        Some(b) => format!("{} with opacity {}", b.name, mask.name),
        None => format!("opacity {}", mask.name),
    };
    // A base that failed to decode is the fallback checker; it is still a valid RGBA8 image.
    TextureData::from_rgba8(name, width, height, ColorSpace::Srgb, pixels)
        .expect("width * height * 4 bytes, both sides at least 1")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn texture(width: u32, height: u32, texels: &[[u8; 4]], space: ColorSpace) -> TextureData {
        TextureData::from_rgba8("t", width, height, space, texels.concat()).unwrap()
    }

    #[test]
    fn a_grey_mask_of_another_size_becomes_the_base_alpha_and_keeps_its_colour() {
        let base = texture(2, 2, &[[10, 20, 30, 255]; 4], ColorSpace::Srgb);
        // 4x1: left half opaque, right half clear, as a grey image.
        let mask = texture(4, 1, &[[255; 4], [255; 4], [0, 0, 0, 255], [0, 0, 0, 255]], ColorSpace::Linear);
        let out = with_opacity(Some(&base), &mask);
        assert_eq!((out.width, out.height, out.color_space), (2, 2, ColorSpace::Srgb));
        let alpha: Vec<u8> = out.mips[0].chunks_exact(4).map(|t| t[3]).collect();
        assert_eq!(alpha, [255, 0, 255, 0]);
        assert!(out.mips[0].chunks_exact(4).all(|t| t[..3] == [10, 20, 30]));
        assert_eq!(out.mips.len(), 1, "one level: the mips are made from it on upload");
    }

    #[test]
    fn a_mask_with_alpha_is_read_from_its_alpha_and_no_base_means_white() {
        let mask = texture(1, 2, &[[200, 0, 0, 0], [200, 0, 0, 255]], ColorSpace::Linear);
        let out = with_opacity(None, &mask);
        assert_eq!(out.mips[0], [255, 255, 255, 0, 255, 255, 255, 255]);
    }
}
