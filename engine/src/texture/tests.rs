use super::*;

fn temp_dir(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("coal-engine-{}-{test}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir is writable");
    dir
}

fn assert_chain_complete(t: &TextureData) {
    let expected_levels = 32 - t.width.max(t.height).leading_zeros();
    assert_eq!(t.mips.len(), expected_levels as usize, "{}", t.name);
    for (level, data) in t.mips.iter().enumerate() {
        let (w, h) = t.mip_extent(level);
        assert_eq!(data.len(), (w * h * 4) as usize, "{} level {level}", t.name);
    }
    assert_eq!(t.mip_extent(t.mips.len() - 1), (1, 1));
}

#[test]
fn loaded_png_has_full_mip_chain() {
    let dir = temp_dir("png");
    let path = dir.join("gradient.png");
    let img = image::RgbaImage::from_fn(12, 5, |x, y| image::Rgba([x as u8 * 20, y as u8 * 50, 0, 255]));
    img.save(&path).expect("png encodes");
    let t = load_texture(&path, ColorSpace::Srgb).expect("png loads");
    assert_eq!((t.width, t.height), (12, 5));
    assert_eq!(&t.mips[0][..4], &[0, 0, 0, 255]);
    assert_eq!(t.mips.len(), 1, "loaders give the first level; the GPU makes the rest");
    assert_chain_complete(&t.clone().with_cpu_mips());
    assert_eq!(t.name, "gradient.png");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn missing_file_is_io_error_naming_the_path() {
    let e = load_texture(Path::new("no/such/texture.png"), ColorSpace::Linear).expect_err("missing");
    assert!(matches!(e, AssetError::Io { .. }), "{e:?}");
    assert!(e.to_string().starts_with("no/such/texture.png: "), "{e}");
}

#[test]
fn garbage_file_is_image_error_naming_the_path() {
    let dir = temp_dir("garbage");
    let path = dir.join("broken.png");
    std::fs::write(&path, b"\x89PNG\r\n\x1a\nthis is not a png").expect("writable");
    let e = load_texture(&path, ColorSpace::Srgb).expect_err("corrupt");
    assert!(matches!(e, AssetError::Image { .. }), "{e:?}");
    assert!(e.to_string().contains("broken.png"), "{e}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn parallel_loading_keeps_request_order() {
    let dir = temp_dir("parallel");
    let a = dir.join("a.png");
    image::RgbaImage::from_pixel(4, 4, image::Rgba([1, 2, 3, 4])).save(&a).expect("png encodes");
    let requests = vec![
        (a.clone(), ColorSpace::Linear),
        (dir.join("missing.png"), ColorSpace::Srgb),
        (a, ColorSpace::Srgb),
    ];
    let results = load_textures_parallel(&requests);
    assert_eq!(results.len(), 3);
    assert_eq!(results[0].as_ref().map(|t| t.color_space).ok(), Some(ColorSpace::Linear));
    assert!(results[1].as_ref().is_err_and(|e| e.to_string().contains("missing.png")));
    assert_eq!(results[2].as_ref().map(|t| t.color_space).ok(), Some(ColorSpace::Srgb));
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn fallback_is_a_64px_magenta_black_checker_with_mips() {
    let t = fallback_texture();
    assert_eq!((t.width, t.height), (64, 64));
    assert_chain_complete(&t.clone().with_cpu_mips());
    let texel = |x: usize, y: usize| &t.mips[0][(y * 64 + x) * 4..][..4];
    assert_eq!(texel(0, 0), &[255, 0, 255, 255]);
    assert_eq!(texel(7, 7), &[255, 0, 255, 255]);
    assert_eq!(texel(8, 0), &[0, 0, 0, 255]);
    assert_eq!(texel(8, 8), &[255, 0, 255, 255]);
}

#[test]
fn solid_is_one_texel() {
    let t = TextureData::solid([128, 128, 255, 255]);
    assert_eq!((t.width, t.height), (1, 1));
    assert_eq!(t.mips, vec![vec![128, 128, 255, 255]]);
    assert_chain_complete(&t);
}

#[test]
fn from_rgba8_rejects_mismatched_sizes() {
    assert!(TextureData::from_rgba8("x", 2, 2, ColorSpace::Linear, vec![0; 15]).is_none());
    assert!(TextureData::from_rgba8("x", 0, 2, ColorSpace::Linear, vec![]).is_none());
    assert!(TextureData::from_rgba8("x", u32::MAX, u32::MAX, ColorSpace::Linear, vec![]).is_none());
}

/// A BMP header (no checksum to forge) claiming `width` x `height` 24-bit texels, with no
/// texel data after it.
fn bmp_header(width: i32, height: i32) -> Vec<u8> {
    let mut b = Vec::new();
    b.extend_from_slice(b"BM");
    b.extend_from_slice(&54u32.to_le_bytes()); // file size (a lie: no texels follow)
    b.extend_from_slice(&0u32.to_le_bytes());
    b.extend_from_slice(&54u32.to_le_bytes()); // texel data offset
    b.extend_from_slice(&40u32.to_le_bytes()); // BITMAPINFOHEADER
    b.extend_from_slice(&width.to_le_bytes());
    b.extend_from_slice(&height.to_le_bytes());
    b.extend_from_slice(&1u16.to_le_bytes());
    b.extend_from_slice(&24u16.to_le_bytes());
    b.extend_from_slice(&[0; 24]);
    b
}

/// A PNG chunk: length, type, data and CRC-32 (IEEE, reflected, bit by bit: a test needs no
/// table).
fn png_chunk(kind: &[u8; 4], data: &[u8]) -> Vec<u8> {
    let mut typed = kind.to_vec();
    typed.extend_from_slice(data);
    let mut crc = !0u32;
    for &byte in &typed {
        crc ^= u32::from(byte);
        for _ in 0..8 {
            crc = if crc & 1 == 1 { (crc >> 1) ^ 0xEDB8_8320 } else { crc >> 1 };
        }
    }
    let mut chunk = (data.len() as u32).to_be_bytes().to_vec();
    chunk.extend_from_slice(&typed);
    chunk.extend_from_slice(&(!crc).to_be_bytes());
    chunk
}

/// A PNG claiming `width` x `height` RGBA8 texels whose image data is a few bytes only.
fn png_header(width: u32, height: u32) -> Vec<u8> {
    let mut header = width.to_be_bytes().to_vec();
    header.extend_from_slice(&height.to_be_bytes());
    header.extend_from_slice(&[8, 6, 0, 0, 0]);
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    png.extend_from_slice(&png_chunk(b"IHDR", &header));
    // zlib header of a stored stream, then nothing: the decoder needs texels only later.
    png.extend_from_slice(&png_chunk(b"IDAT", &[0x78, 0x01]));
    png
}

#[test]
fn a_png_claiming_100k_by_100k_texels_is_refused_from_its_header_by_name() {
    let e = load_texture_bytes(&png_header(100_000, 100_000), Path::new("huge.png"), ColorSpace::Srgb)
        .unwrap_err();
    let message = e.to_string();
    assert!(message.starts_with("huge.png: ") && message.contains("100000x100000"), "{message}");
}

#[test]
fn an_image_within_the_side_limit_but_over_the_texel_budget_is_refused() {
    // 16384 x 16384 is 1 GiB as RGBA8: each side is acceptable, the product is not.
    let e = decode_image_bytes(&bmp_header(16384, 16384), Path::new("big.bmp")).unwrap_err();
    assert!(e.to_string().contains(&MAX_IMAGE_TEXELS.to_string()), "{e}");
    // A header at the budget gets past the check and fails on its missing texels instead.
    let e = decode_image_bytes(&bmp_header(8192, 4096), Path::new("big.bmp")).unwrap_err();
    assert!(!e.to_string().contains(&MAX_IMAGE_TEXELS.to_string()), "{e}");
}

#[test]
fn a_truncated_png_is_an_error_naming_the_file() {
    let mut png = Vec::new();
    image::RgbaImage::from_pixel(16, 16, image::Rgba([1, 2, 3, 255]))
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .expect("png encodes");
    for len in [8, 20, 33, png.len() / 2, png.len() - 12] {
        let e = load_texture_bytes(&png[..len], Path::new("cut.png"), ColorSpace::Srgb).unwrap_err();
        assert!(e.to_string().starts_with("cut.png: "), "{len} bytes: {e}");
    }
}
