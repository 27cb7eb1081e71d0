//! Image error against a reference: NVIDIA's FLIP (perceptual, what a viewer would notice when
//! flipping between the two) and PSNR (plain per-channel error).

use image::RgbaImage;

/// How far an image is from its reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImageError {
    /// Mean of FLIP's per-pixel error map, 0 (identical) to 1.
    pub flip_mean: f64,
    /// Peak signal-to-noise ratio over the 8-bit sRGB RGB channels, dB; infinite when identical.
    pub psnr_db: f64,
}

impl ImageError {
    /// PSNR for a table: `inf` when the images are identical.
    pub fn psnr_text(&self) -> String {
        if self.psnr_db.is_infinite() {
            "inf".to_owned()
        } else {
            format!("{:.2}", self.psnr_db)
        }
    }
}

/// PSNR of two RGBA8 buffers over RGB (alpha ignored: the output is opaque), in dB.
pub fn psnr(reference: &[u8], test: &[u8]) -> f64 {
    assert_eq!(reference.len(), test.len(), "PSNR of images of different sizes");
    let (mut sum, mut n) = (0u64, 0u64);
    for (a, b) in reference.chunks_exact(4).zip(test.chunks_exact(4)) {
        for c in 0..3 {
            let d = u64::from(a[c].abs_diff(b[c]));
            sum += d * d;
            n += 1;
        }
    }
    if sum == 0 {
        return f64::INFINITY;
    }
    let mse = sum as f64 / n as f64;
    10.0 * (255.0f64 * 255.0 / mse).log10()
}

fn rgb(image: &RgbaImage) -> nv_flip::FlipImageRgb8 {
    let data: Vec<u8> = image.pixels().flat_map(|p| [p[0], p[1], p[2]]).collect();
    nv_flip::FlipImageRgb8::with_data(image.width(), image.height(), &data)
}

/// The mean FLIP error of `test` against `reference` (both sRGB), at FLIP's default viewing
/// distance (67 pixels per degree: a 0.7 m away 24" 4K monitor).
pub fn flip_mean(reference: &RgbaImage, test: &RgbaImage) -> f64 {
    assert_eq!(reference.dimensions(), test.dimensions(), "FLIP of images of different sizes");
    let map = nv_flip::flip(rgb(reference), rgb(test), nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    f64::from(nv_flip::FlipPool::from_image(&map).mean())
}

/// FLIP mean and PSNR of `test` against `reference`.
pub fn compare(reference: &RgbaImage, test: &RgbaImage) -> ImageError {
    ImageError { flip_mean: flip_mean(reference, test), psnr_db: psnr(reference.as_raw(), test.as_raw()) }
}
