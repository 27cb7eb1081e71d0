//! Skyboxes: an equirectangular HDR image, or a cube of six images, decoded to one linear
//! equirectangular image that the sky pass samples (a cube is resampled at load, so the
//! device has one sky format and one shader path).
//!
//! Directions map to the equirectangular image as u = 1/2 + atan2(x, -z) / 2 pi (u = 1/2 looks
//! down -Z) and v = acos(y) / pi (v = 0 is straight up), as shaders-glsl/sky.frag reads it. Cube
//! faces follow the usual cube-map convention (+X, -X, +Y, -Y, +Z, -Z; the image's top row
//! first).

use crate::error::AssetError;
use glam::Vec3;
use std::f32::consts::PI;
use std::path::{Path, PathBuf};

/// Where a skybox comes from.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum SkyboxSource {
    /// An equirectangular image (an HDR such as `.hdr`, or an 8-bit sRGB image).
    Equirect(PathBuf),
    /// Six square images: +X, -X, +Y, -Y, +Z, -Z.
    Cube([PathBuf; 6]),
}

/// A decoded skybox: linear RGBA, every value finite and within half-float range.
#[derive(Clone, Debug, PartialEq)]
pub struct SkyboxImage {
    /// Width in texels (twice the height for a resampled cube).
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// Row-major texels, top row first.
    pub texels: Vec<[f32; 4]>,
}

/// Largest finite half float: brighter texels (a sun in an HDR) are clamped to it, and NaN or
/// negative ones become 0, so the sky can never put a non-finite value in a pixel.
pub const MAX_SKY_RADIANCE: f32 = 65504.0;

fn sanitize(x: f32) -> f32 {
    if x.is_nan() {
        0.0
    } else {
        x.clamp(0.0, MAX_SKY_RADIANCE)
    }
}

fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// Decodes one image file to linear RGBA: floating-point images (HDR, EXR) are linear already,
/// 8- and 16-bit ones are sRGB-encoded.
fn decode(path: &Path) -> Result<SkyboxImage, AssetError> {
    decode_skybox_bytes(&crate::asset_file::read_asset_file(path)?, path)
}

/// Decodes one skybox image (an equirectangular sky or one cube face) from a file's contents,
/// already read, to linear RGBA texels that are all finite and within half-float range;
/// `path` names the file in errors.
pub fn decode_skybox_bytes(bytes: &[u8], path: &Path) -> Result<SkyboxImage, AssetError> {
    let image = crate::texture::decode_image_bytes(bytes, path)?;
    let linear = matches!(image.color(), image::ColorType::Rgb32F | image::ColorType::Rgba32F);
    let rgba = image.into_rgba32f();
    let (width, height) = rgba.dimensions();
    if width == 0 || height == 0 {
        return Err(AssetError::Image { path: path.to_path_buf(), message: "the image is empty".into() });
    }
    let texels = rgba
        .pixels()
        .map(|p| {
            let c = |x: f32| sanitize(if linear { x } else { srgb_to_linear(x) });
            [c(p[0]), c(p[1]), c(p[2]), 1.0]
        })
        .collect();
    Ok(SkyboxImage { width, height, texels })
}

/// The unit direction at equirectangular coordinates (u, v) in [0, 1]^2.
pub fn equirect_direction(u: f32, v: f32) -> Vec3 {
    let (phi, theta) = ((u - 0.5) * 2.0 * PI, v * PI);
    Vec3::new(theta.sin() * phi.sin(), theta.cos(), -theta.sin() * phi.cos())
}

/// The cube face (+X, -X, +Y, -Y, +Z, -Z as 0..5) `dir` points through and its (u, v) on that
/// face in [0, 1], v = 0 at the image's top row. A zero direction reads face 0's centre.
pub fn cube_face_uv(dir: Vec3) -> (usize, f32, f32) {
    let a = dir.abs();
    let (face, sc, tc, ma) = if a.x >= a.y && a.x >= a.z {
        if dir.x >= 0.0 {
            (0, -dir.z, -dir.y, a.x)
        } else {
            (1, dir.z, -dir.y, a.x)
        }
    } else if a.y >= a.z {
        if dir.y >= 0.0 {
            (2, dir.x, dir.z, a.y)
        } else {
            (3, dir.x, -dir.z, a.y)
        }
    } else if dir.z >= 0.0 {
        (4, dir.x, -dir.y, a.z)
    } else {
        (5, -dir.x, -dir.y, a.z)
    };
    if ma <= 0.0 {
        return (0, 0.5, 0.5);
    }
    (face, (sc / ma + 1.0) * 0.5, (tc / ma + 1.0) * 0.5)
}

fn bilinear(image: &SkyboxImage, u: f32, v: f32) -> [f32; 4] {
    let x = (u * image.width as f32 - 0.5).clamp(0.0, image.width as f32 - 1.0);
    let y = (v * image.height as f32 - 0.5).clamp(0.0, image.height as f32 - 1.0);
    let (x0, y0) = (x.floor() as u32, y.floor() as u32);
    let (x1, y1) = ((x0 + 1).min(image.width - 1), (y0 + 1).min(image.height - 1));
    let (fx, fy) = (x - x0 as f32, y - y0 as f32);
    let at = |x: u32, y: u32| image.texels[(y * image.width + x) as usize];
    let mut out = [0.0; 4];
    for (c, o) in out.iter_mut().enumerate() {
        let top = at(x0, y0)[c] * (1.0 - fx) + at(x1, y0)[c] * fx;
        let bottom = at(x0, y1)[c] * (1.0 - fx) + at(x1, y1)[c] * fx;
        *o = top * (1.0 - fy) + bottom * fy;
    }
    out
}

/// Resamples six square faces of one size into an equirectangular image 4 x 2 faces large.
pub fn cube_to_equirect(faces: &[SkyboxImage; 6]) -> SkyboxImage {
    let size = faces[0].width.max(1);
    let (width, height) = (4 * size, 2 * size);
    let mut texels = Vec::with_capacity((width * height) as usize);
    for y in 0..height {
        for x in 0..width {
            let dir = equirect_direction((x as f32 + 0.5) / width as f32, (y as f32 + 0.5) / height as f32);
            let (face, u, v) = cube_face_uv(dir);
            texels.push(bilinear(&faces[face], u, v));
        }
    }
    SkyboxImage { width, height, texels }
}

/// Loads a skybox; an error names the file that failed.
pub fn load_skybox(source: &SkyboxSource) -> Result<SkyboxImage, AssetError> {
    match source {
        SkyboxSource::Equirect(path) => decode(path),
        SkyboxSource::Cube(paths) => {
            let mut faces = Vec::with_capacity(6);
            for path in paths {
                let face = decode(path)?;
                if face.width != face.height
                    || faces.first().is_some_and(|f: &SkyboxImage| f.width != face.width)
                {
                    return Err(AssetError::Image {
                        path: path.clone(),
                        message: format!(
                            "cube faces must be square and all the same size; this one is {}x{}",
                            face.width, face.height
                        ),
                    });
                }
                faces.push(face);
            }
            let faces: [SkyboxImage; 6] = faces.try_into().expect("six faces");
            Ok(cube_to_equirect(&faces))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equirect_centre_looks_down_minus_z_and_the_top_row_up() {
        assert!(equirect_direction(0.5, 0.5).abs_diff_eq(Vec3::NEG_Z, 1e-6));
        assert!(equirect_direction(0.75, 0.5).abs_diff_eq(Vec3::X, 1e-6));
        assert!(equirect_direction(0.3, 0.0).abs_diff_eq(Vec3::Y, 1e-6));
    }

    #[test]
    fn cube_faces_follow_the_cube_map_convention() {
        assert_eq!(cube_face_uv(Vec3::X), (0, 0.5, 0.5));
        assert_eq!(cube_face_uv(Vec3::NEG_Y).0, 3);
        // +Z face: +X to the right, +Y at the top (v = 0).
        let (face, u, v) = cube_face_uv(Vec3::new(0.5, 0.5, 1.0));
        assert_eq!((face, u, v), (4, 0.75, 0.25));
        assert_eq!(cube_face_uv(Vec3::ZERO), (0, 0.5, 0.5));
    }

    #[test]
    fn a_cube_of_six_colours_resamples_to_the_same_colours_by_direction() {
        let colours = [
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 1.0],
            [1.0, 0.0, 1.0],
        ];
        let faces =
            colours.map(|c| SkyboxImage { width: 4, height: 4, texels: vec![[c[0], c[1], c[2], 1.0]; 16] });
        let sky = cube_to_equirect(&faces);
        assert_eq!((sky.width, sky.height), (16, 8));
        let at = |dir: Vec3| {
            let (u, v) = ((0.5 + dir.x.atan2(-dir.z) / (2.0 * PI)), dir.y.clamp(-1.0, 1.0).acos() / PI);
            bilinear(&sky, u, v)
        };
        assert_eq!(at(Vec3::new(1.0, 0.1, 0.1).normalize())[..3], colours[0]);
        assert_eq!(at(Vec3::new(0.1, -1.0, 0.2).normalize())[..3], colours[3]);
        assert_eq!(at(Vec3::new(0.1, 0.1, -1.0).normalize())[..3], colours[5]);
    }

    #[test]
    fn hdr_values_beyond_half_range_and_nan_are_made_finite() {
        assert_eq!(sanitize(1e9), MAX_SKY_RADIANCE);
        assert_eq!(sanitize(f32::NAN), 0.0);
        assert_eq!(sanitize(f32::INFINITY), MAX_SKY_RADIANCE);
        assert_eq!(sanitize(-3.0), 0.0);
    }

    #[test]
    fn missing_and_non_square_files_are_errors_naming_the_file() {
        let e = load_skybox(&SkyboxSource::Equirect("/nonexistent/sky.hdr".into())).unwrap_err();
        assert!(e.to_string().contains("/nonexistent/sky.hdr"), "{e}");
        let dir = std::env::temp_dir().join(format!("coal-skybox-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let face = dir.join("wide.png");
        image::RgbaImage::from_pixel(4, 2, image::Rgba([9, 9, 9, 255])).save(&face).unwrap();
        let e = load_skybox(&SkyboxSource::Cube(std::array::from_fn(|_| face.clone()))).unwrap_err();
        assert!(e.to_string().contains("wide.png") && e.to_string().contains("square"), "{e}");
    }
}
