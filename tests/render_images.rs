//! The forward pass end to end under validation: the golden demo image, lighting direction,
//! and readback of every target format.

mod common;

use coal::scenes::{demo_scene, single_mesh_scene, LoadedScene};
use coal_engine::glam::Vec3;
use coal_engine::MeshData;
use coal_vk::vk;
use common::{aces, fraction_differing, psnr, render_validated, render_validated_with};
use common::{
    golden_passes, golden_score, GOLDEN_CHANNEL_TOLERANCE, GOLDEN_MAX_DIFFERING, GOLDEN_MAX_FLIP_MEAN,
};
use std::path::Path;

#[test]
fn demo_scene_matches_the_golden_image() {
    let mut scene = demo_scene().expect("demo scene loads");
    let output = render_validated(&mut scene, (256, 256), vk::Format::R8G8B8A8_SRGB);
    let rendered = output.image.to_rgba8();
    let golden_path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/demo_256.png");
    if std::env::var_os("COAL_BLESS").is_some() {
        image::save_buffer(&golden_path, &rendered, 256, 256, image::ColorType::Rgba8).expect("write golden");
        eprintln!("blessed {}", golden_path.display());
        return;
    }
    let golden = image::open(&golden_path)
        .unwrap_or_else(|e| panic!("{}: {e} (run with COAL_BLESS=1 to create it)", golden_path.display()))
        .to_rgba8();
    assert_eq!(golden.dimensions(), (256, 256));
    let rendered_image = image::RgbaImage::from_raw(256, 256, rendered.clone()).expect("an RGBA8 image");
    let (flip, differing) = golden_score(&golden, &rendered_image);
    if !golden_passes((flip, differing)) {
        let failed = std::env::temp_dir().join("coal_demo_256_actual.png");
        let _ = image::save_buffer(&failed, &rendered, 256, 256, image::ColorType::Rgba8);
        panic!(
            "demo render differs from {}: FLIP mean {flip:.5} (max {GOLDEN_MAX_FLIP_MEAN}), {:.3}% pixels off by \
             more than {GOLDEN_CHANNEL_TOLERANCE} (max {:.3}%); actual image in {}",
            golden_path.display(),
            differing * 100.0,
            GOLDEN_MAX_DIFFERING * 100.0,
            failed.display()
        );
    }
}

/// A white sphere seen along -Z, lit by a sun travelling along `light_dir`.
fn sphere_scene(light_dir: Vec3) -> LoadedScene {
    single_mesh_scene(MeshData::uv_sphere(1.0, 48, 24), Vec3::NEG_Z, light_dir)
}

/// Mean luminance of the object's pixels (non-background) in the left and right halves.
fn half_brightness(pixels: &[[f32; 4]], width: usize) -> (f32, f32) {
    let (mut left, mut right, mut nl, mut nr) = (0.0, 0.0, 0, 0);
    for (i, p) in pixels.iter().enumerate() {
        let lum = 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2];
        if lum <= 0.0 {
            continue;
        }
        if i % width < width / 2 {
            left += lum;
            nl += 1;
        } else {
            right += lum;
            nr += 1;
        }
    }
    assert!(nl > 100 && nr > 100, "the sphere must cover both halves ({nl}, {nr} pixels)");
    (left / nl as f32, right / nr as f32)
}

#[test]
fn object_is_lit_from_the_lights_side() {
    // The camera looks along -Z, so +X is on the right of the image.
    for (light_dir, lit_on_right) in [(Vec3::NEG_X, true), (Vec3::X, false)] {
        let output =
            render_validated(&mut sphere_scene(light_dir), (128, 128), vk::Format::R32G32B32A32_SFLOAT);
        let (left, right) = half_brightness(&output.image.to_f32(), 128);
        let (lit, unlit) = if lit_on_right { (right, left) } else { (left, right) };
        assert!(
            lit > 4.0 * unlit,
            "light along {light_dir}: lit half {lit:.3} should be far brighter than the other {unlit:.3}"
        );
    }
}

#[test]
fn every_target_format_reads_back_the_same_image() {
    let mut scene = demo_scene().expect("demo scene loads");
    let formats =
        [vk::Format::R8G8B8A8_SRGB, vk::Format::R16G16B16A16_SFLOAT, vk::Format::R32G32B32A32_SFLOAT];
    // Without bloom, the background is exactly the tonemapped clear colour.
    let images: Vec<_> = formats
        .iter()
        .map(|&f| render_validated_with(&mut scene, (96, 96), f, &["bloom=off"]).image)
        .collect();
    let bg = scene.scene.environment.background;
    let bg = coal_engine::glam::Vec3::new(aces(bg.x), aces(bg.y), aces(bg.z));

    // The top-left corner is background. The clear colour goes through the RGBA16F HDR image
    // before tonemapping: half floats near 0.03 are 1.5e-5 apart, hence the tolerance.
    let f32_corner = images[2].to_f32()[0];
    for c in 0..3 {
        assert!((f32_corner[c] - bg[c]).abs() < 1e-4, "float readback {f32_corner:?} vs {bg}");
    }
    let f16_corner = images[1].to_f32()[0];
    for c in 0..3 {
        assert!((f16_corner[c] - f32_corner[c]).abs() < 1e-3, "half readback {f16_corner:?}");
    }
    let srgb_corner = &images[0].data[0..4];
    let expected = coal_vk::readback::linear_to_srgb(bg.x) * 255.0;
    assert!((srgb_corner[0] as f32 - expected).abs() <= 1.0, "sRGB readback {srgb_corner:?} vs {expected}");

    // Whole images agree once encoded the same way.
    let reference = images[0].to_rgba8();
    for (format, image) in formats.iter().zip(&images).skip(1) {
        let p = psnr(&reference, &image.to_rgba8());
        assert!(p > 40.0, "{format:?} readback differs from RGBA8: PSNR {p:.1} dB");
    }
}

/// A list long enough to be cut into chunks is recorded into one secondary per chunk, on
/// several workers, and gives exactly the image one worker records.
#[test]
fn long_display_lists_are_split_across_workers_without_changing_the_image() {
    use coal::headless::{render_scene, RenderOptions};
    use coal_engine::frame::{MaterialAsset, MaterialId, MeshId, ModelSource};
    use coal_engine::scene::{Render, Transform};
    let mut scene = single_mesh_scene(
        MeshData::cuboid(Vec3::splat(0.05)),
        Vec3::new(0.3, -0.5, -1.0),
        Vec3::new(0.2, -1.0, -0.3),
    );
    scene.scene.assets.materials.push(MaterialAsset::default());
    let model =
        scene.scene.assets.add_model("small", vec![(MeshId(0), MaterialId(1))], ModelSource::Generated);
    for i in 0..900 {
        let at = Vec3::new((i % 30) as f32 * 0.12 - 1.8, 0.0, (i / 30) as f32 * 0.12 - 1.8);
        scene.scene.world.spawn((Transform::from_translation(at), Render::new(model)));
    }
    scene.update(0.0);
    // Frame the whole grid so every box survives the camera's frustum.
    let grid = coal_engine::Aabb::new(Vec3::new(-1.9, -0.1, -1.9), Vec3::new(1.9, 0.1, 1.9));
    scene.camera = Some(coal_engine::Camera::framing(&grid, 0.8, Vec3::new(0.3, -0.8, -1.0)));
    let mut images = Vec::new();
    for workers in [1, 2] {
        let options = RenderOptions {
            size: (96, 96),
            validation: coal_vk::Validation::Required,
            workers,
            // Instancing off: a draw call per box, so the list is long enough to be cut.
            settings: coal_engine::settings::RenderSettings::from_assignments(&[
                "shadows=off",
                "bloom=off",
                "instancing=off",
            ])
            .unwrap(),
            ..RenderOptions::default()
        };
        let output = render_scene(&mut scene, &options).expect("render");
        common::assert_clean(&output.messages);
        let forward = output.stats.passes.iter().position(|p| p == "forward").unwrap();
        assert!(output.stats.draws[forward] > 512, "{} draws", output.stats.draws[forward]);
        assert_eq!(output.stats.secondaries[forward], workers, "one chunk per worker");
        images.push(output.image.to_rgba8());
    }
    assert_eq!(images[0], images[1], "chunked recording must not change the image");
}

/// 900 boxes of one mesh and material (every seventh mirrored) over a ground, casting shadows:
/// with instancing each pass draws each (mesh, material, winding) once, the shadow pass too,
/// and the image is exactly the one a draw call per box gives.
#[test]
fn copies_of_a_mesh_are_one_instanced_draw_per_pass_and_render_the_same_image() {
    use coal::headless::{render_scene, RenderOptions};
    use coal_engine::frame::{MaterialAsset, MaterialId, MeshId, ModelSource};
    use coal_engine::scene::{Light, Render, Transform};
    let ground = MeshData::cuboid(Vec3::new(4.0, 0.1, 4.0));
    let mut scene = single_mesh_scene(ground, Vec3::new(0.3, -0.8, -1.0), Vec3::new(0.4, -1.0, -0.2));
    for (_, light) in scene.scene.world.query_mut::<&mut Light>() {
        light.casts_shadows = true;
    }
    let assets = &mut scene.scene.assets;
    assets.meshes.push(MeshData::cuboid(Vec3::splat(0.05)).into());
    assets.materials.push(MaterialAsset::default());
    let model = assets.add_model("box", vec![(MeshId(1), MaterialId(1))], ModelSource::Generated);
    for i in 0..900 {
        let at = Vec3::new((i % 30) as f32 * 0.12 - 1.8, 0.3, (i / 30) as f32 * 0.12 - 1.8);
        let scale = if i % 7 == 0 { Vec3::new(-1.0, 1.0, 1.0) } else { Vec3::ONE };
        let transform = Transform { scale, ..Transform::from_translation(at) };
        scene.scene.world.spawn((transform, Render::new(model)));
    }
    scene.update(0.0);
    let grid = coal_engine::Aabb::new(Vec3::new(-2.0, -0.1, -2.0), Vec3::new(2.0, 0.4, 2.0));
    scene.camera = Some(coal_engine::Camera::framing(&grid, 0.8, Vec3::new(0.3, -0.8, -1.0)));
    let mut images = Vec::new();
    for instancing in ["on", "off"] {
        let settings = ["bloom=off".to_owned(), format!("instancing={instancing}")];
        let options = RenderOptions {
            size: (96, 96),
            validation: coal_vk::Validation::Required,
            workers: 2,
            settings: coal_engine::settings::RenderSettings::from_assignments(&settings).unwrap(),
            ..RenderOptions::default()
        };
        let output = render_scene(&mut scene, &options).expect("render");
        common::assert_clean(&output.messages);
        let stats = &output.stats;
        let calls = |pass: &str| {
            let i = stats.passes.iter().position(|p| p == pass).unwrap_or_else(|| panic!("no {pass} pass"));
            (stats.draw_calls[i], stats.draws[i])
        };
        if instancing == "on" {
            // The ground, the boxes, the mirrored boxes: the shadow pass binds no materials but
            // draws the same three groups.
            assert_eq!(calls("forward"), (3, 901));
            assert_eq!(calls("shadow 0"), (3, 901));
        } else {
            assert_eq!(calls("forward"), (901, 901));
        }
        images.push(output.image.to_rgba8());
    }
    assert!(images[0] == images[1], "instanced draws must render exactly the image of a call per draw");
}

/// Forward and deferred shading of the opaque demo scene give the same image: both run the
/// same lighting code (shaders-glsl/shading.glsl); the deferred path only loses precision in
/// the G-buffer (8-bit sRGB albedo, half-float normals).
#[test]
fn forward_and_deferred_agree() {
    const MIN_PSNR_DB: f64 = 45.0;
    const CHANNEL_TOLERANCE: u8 = 8;
    let mut scene = demo_scene().expect("demo scene loads");
    let forward = render_validated_with(&mut scene, (192, 192), vk::Format::R8G8B8A8_SRGB, &["path=forward"]);
    let deferred =
        render_validated_with(&mut scene, (192, 192), vk::Format::R8G8B8A8_SRGB, &["path=deferred"]);
    assert!(
        deferred.stats.passes.iter().any(|p| p == "gbuffer")
            && deferred.stats.passes.iter().any(|p| p == "lighting")
    );
    assert!(!deferred.stats.passes.iter().any(|p| p == "forward"));
    let (a, b) = (forward.image.to_rgba8(), deferred.image.to_rgba8());
    let psnr = psnr(&a, &b);
    let off = fraction_differing(&a, &b, CHANNEL_TOLERANCE);
    assert!(psnr >= MIN_PSNR_DB, "forward vs deferred PSNR {psnr:.1} dB < {MIN_PSNR_DB}");
    assert!(off < 0.001, "{:.3}% of pixels differ by more than {CHANNEL_TOLERANCE}", off * 100.0);
}

/// The glTF material suite (every texture slot, vertex colours, UV set 1) gives the same image on
/// both paths: the deferred one carries emission and occlusion in the G-buffer's emission
/// target, which only frames with such materials get.
#[test]
fn gltf_materials_agree_between_forward_and_deferred() {
    const MIN_PSNR_DB: f64 = 40.0;
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/scenes/gltf_pbr.scene.ron");
    let mut scene = coal::headless::load_scene(None, Some(&path)).expect("the glTF scene loads");
    let size = (192, 192);
    let forward =
        render_validated_with(&mut scene, size, vk::Format::R8G8B8A8_SRGB, &["path=forward", "bloom=off"]);
    let deferred =
        render_validated_with(&mut scene, size, vk::Format::R8G8B8A8_SRGB, &["path=deferred", "bloom=off"]);
    let (a, b) = (forward.image.to_rgba8(), deferred.image.to_rgba8());
    let same = psnr(&a, &b);
    assert!(same >= MIN_PSNR_DB, "forward vs deferred PSNR {same:.1} dB < {MIN_PSNR_DB}");
    // Emission and occlusion reach the deferred image: without them it is another image.
    let mut plain = coal::headless::load_scene(None, Some(&path)).expect("loads");
    for m in &mut plain.scene.assets.materials {
        m.material.emissive = [0.0; 3];
        m.occlusion_texture = None;
    }
    let dark =
        render_validated_with(&mut plain, size, vk::Format::R8G8B8A8_SRGB, &["path=deferred", "bloom=off"]);
    let dark_psnr = psnr(&dark.image.to_rgba8(), &b);
    assert!(dark_psnr < MIN_PSNR_DB, "emission and occlusion must show: PSNR {dark_psnr:.1} dB without them");
}

/// 100 lights (the scene's sun, 98 point lights on a grid and one more at the centre) are all
/// shaded on both paths: changing the colour of the 100th changes the image.
#[test]
fn a_hundred_lights_are_all_shaded() {
    use coal_engine::scene::{Light, LightKind, Transform};
    let point =
        |color: Vec3| Light { kind: LightKind::Point, color, intensity: 0.5, range: 0.8, ..Light::default() };
    let make = |grid: usize, last: Option<Vec3>| {
        let mut scene = single_mesh_scene(MeshData::plane(8.0, 1.0), Vec3::new(0.0, -1.0, -0.3), Vec3::NEG_Y);
        for i in 0..grid {
            let at = Vec3::new((i % 10) as f32 * 0.8 - 3.6, 0.3, (i / 10) as f32 * 0.8 - 3.6);
            scene.scene.spawn_light(point(Vec3::ONE), Transform::from_translation(at));
        }
        if let Some(color) = last {
            scene.scene.spawn_light(point(color), Transform::from_translation(Vec3::new(0.0, 0.3, 0.0)));
        }
        scene.update(0.0);
        assert_eq!(scene.frame(1.0).lights.len(), 1 + grid + last.is_some() as usize);
        scene
    };
    for path in ["path=deferred", "path=forward"] {
        let set = [path, "shadows=off", "bloom=off"];
        let render = |scene: &mut coal::scenes::LoadedScene| {
            render_validated_with(scene, (96, 96), vk::Format::R32G32B32A32_SFLOAT, &set).image.to_f32()
        };
        // Past the 64 lights frames once had room for: the 100th light shows.
        let red = render(&mut make(98, Some(Vec3::X)));
        let green = render(&mut make(98, Some(Vec3::Y)));
        let changed = red.iter().zip(&green).filter(|(a, b)| (a[0] - b[0]).abs() > 1e-3).count();
        assert!(changed > 10, "{path}: the 100th light's colour changed only {changed} pixels");
    }
}

/// `shadow_filter=off` is one nearest compared texel: hard, stair-stepped edges, not the
/// hardware 2x2 of `hw2x2` (the two once gave byte-identical images).
#[test]
fn shadow_filter_off_is_a_nearest_tap_unlike_hw2x2() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/scenes/shadow_spot.scene.ron");
    let render = |filter: &str| {
        let mut scene = coal::headless::load_scene(None, Some(&path)).expect("scene");
        let set = ["bloom=off", "shadow_size=256", filter];
        render_validated_with(&mut scene, (128, 128), vk::Format::R8G8B8A8_SRGB, &set).image.to_rgba8()
    };
    let (off, hw) = (render("shadow_filter=off"), render("shadow_filter=hw2x2"));
    let differing = off.chunks_exact(4).zip(hw.chunks_exact(4)).filter(|(a, b)| a != b).count();
    assert!(differing > 20, "off and hw2x2 differ in only {differing} pixels");
}
