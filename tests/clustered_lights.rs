//! Clustered light culling: a frame that culls its lights into the froxel grid looks like the
//! one that loops over every light, on both paths, and hostile lights stay finite.

mod common;

use coal::scenes::{single_mesh_scene, LoadedScene};
use coal_engine::frame::{MaterialId, MeshId, ModelSource};
use coal_engine::glam::{Quat, Vec3};
use coal_engine::scene::{Light, LightKind, Transform};
use coal_engine::{Camera, MeshData};
use coal_vk::vk;
use common::render_validated_with;
use image::RgbaImage;

/// A 12 m floor with three balls on it, lit by a dim sun, seen from above its near edge.
fn floor_scene() -> LoadedScene {
    let mut scene = single_mesh_scene(MeshData::plane(12.0, 1.0), Vec3::new(0.0, -0.7, -1.0), Vec3::NEG_Y);
    for (_, light) in scene.scene.world.query_mut::<&mut Light>() {
        light.intensity = 0.05;
    }
    let mut camera = Camera::default();
    camera.look_at(Vec3::new(0.0, 4.0, 7.5), Vec3::new(0.0, 0.0, -0.5));
    scene.camera = Some(camera);
    let assets = &mut scene.scene.assets;
    assets.meshes.push(MeshData::uv_sphere(0.8, 24, 12).into());
    let ball = assets.add_model("ball", vec![(MeshId(1), MaterialId(0))], ModelSource::Generated);
    for x in [-3.0, 0.0, 3.0] {
        scene.scene.spawn_model(ball, Transform::from_translation(Vec3::new(x, 0.8, x * 0.5)));
    }
    scene.update(0.0);
    scene
}

/// A small deterministic generator (the same lights on every run).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f32 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
    fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.next()
    }
}

/// `count` coloured point and spot lights over the floor, of ranges from 40 cm to
/// two and a half, some reaching past the edges of the view.
fn spawn_lights(scene: &mut LoadedScene, count: usize) {
    let mut rng = Lcg(17);
    for i in 0..count {
        let at = Vec3::new(rng.range(-7.0, 7.0), rng.range(0.1, 2.5), rng.range(-7.0, 7.0));
        let color = Vec3::new(rng.range(0.2, 1.0), rng.range(0.2, 1.0), rng.range(0.2, 1.0));
        let spot = i % 3 == 0;
        let outer = rng.range(0.1, 1.3);
        let light = Light {
            kind: if spot { LightKind::Spot } else { LightKind::Point },
            color,
            intensity: rng.range(0.3, 2.0),
            range: rng.range(0.4, 2.5),
            inner_cone: outer * 0.7,
            outer_cone: outer,
            casts_shadows: false,
            ..Light::default()
        };
        let down = Vec3::new(rng.range(-0.5, 0.5), -1.0, rng.range(-0.5, 0.5)).normalize();
        let transform = Transform {
            translation: at,
            rotation: Quat::from_rotation_arc(Vec3::NEG_Z, down),
            ..Transform::IDENTITY
        };
        scene.scene.spawn_light(light, transform);
    }
    scene.update(0.0);
}

fn rgba(output: &coal::headless::RenderOutput) -> RgbaImage {
    let image = &output.image;
    RgbaImage::from_raw(image.width, image.height, image.data.clone()).expect("RGBA8 readback")
}

/// Writes `image` where `COAL_TEST_OUT` says, to look at.
fn keep(image: &RgbaImage, name: &str) {
    if let Ok(dir) = std::env::var("COAL_TEST_OUT") {
        image.save(std::path::Path::new(&dir).join(name)).expect("save");
    }
}

/// The largest difference of two HDR renders, relative to the brighter value (at least 1).
fn max_relative_difference(a: &[[f32; 4]], b: &[[f32; 4]]) -> f32 {
    let per_pixel = a
        .iter()
        .zip(b)
        .flat_map(|(p, q)| (0..3).map(move |c| (p[c] - q[c]).abs() / p[c].abs().max(q[c].abs()).max(1.0)));
    per_pixel.fold(0.0, f32::max)
}

#[test]
fn culled_lights_match_the_loop_over_every_light_on_both_paths() {
    let mut scene = floor_scene();
    spawn_lights(&mut scene, 200);
    for path in ["path=forward", "path=deferred"] {
        let mut render = |format, clusters: &str| {
            let output =
                render_validated_with(&mut scene, (160, 120), format, &[path, "bloom=off", clusters]);
            let culled = output.stats.passes.iter().any(|p| p == "light culling");
            assert_eq!(
                culled,
                clusters != "light_clusters=off",
                "{path} {clusters}: {:?}",
                output.stats.passes
            );
            output
        };
        let (culled, all) = (
            render(vk::Format::R8G8B8A8_SRGB, "light_clusters=16x9x24"),
            render(vk::Format::R8G8B8A8_SRGB, "light_clusters=off"),
        );
        let (culled, all) = (rgba(&culled), rgba(&all));
        keep(&culled, &format!("culled-{}.png", &path[5..]));
        keep(&all, &format!("all-{}.png", &path[5..]));
        let error = coal_bench::quality::metrics::compare(&all, &culled);
        // Culling only skips lights that add nothing: what is left is rounding.
        assert!(error.flip_mean < 1e-4, "{path}: FLIP {} PSNR {} dB", error.flip_mean, error.psnr_db);
        let lit = culled.pixels().filter(|p| p[0] > 40 || p[1] > 40 || p[2] > 40).count();
        assert!(lit > culled.pixels().len() / 4, "{path}: only {lit} pixels lit: the lights must show");
        // In HDR too, where a light dropped at the rim of its reach would still show.
        let hdr = vk::Format::R32G32B32A32_SFLOAT;
        let (culled, all) = (render(hdr, "light_clusters=16x9x24"), render(hdr, "light_clusters=off"));
        let difference = max_relative_difference(&culled.image.to_f32(), &all.image.to_f32());
        assert!(difference < 1e-4, "{path}: HDR images differ by {difference}");
    }
}

/// Lights of every degenerate kind at once: no range, a range of a thousand kilometres, inside
/// a ball, at the camera, forty in one place, none and a huge intensity, cones of 0 and 180
/// degrees, and more lights than the frame has room for.
fn hostile_lights(scene: &mut LoadedScene) {
    let eye = scene.camera.expect("the floor scene has a camera").eye;
    let point = |range: f32, intensity: f32| Light {
        kind: LightKind::Point,
        intensity,
        range,
        casts_shadows: false,
        ..Light::default()
    };
    let spot =
        |outer: f32| Light { kind: LightKind::Spot, inner_cone: outer, outer_cone: outer, ..point(3.0, 5.0) };
    let at = |p: Vec3| Transform::from_translation(p);
    let down = |p: Vec3| Transform { rotation: Quat::from_rotation_arc(Vec3::NEG_Z, Vec3::NEG_Y), ..at(p) };
    let lights = [
        (point(0.0, 5.0), at(Vec3::new(-1.0, 0.5, 1.0))),
        (point(1e6, 1.0), at(Vec3::new(1.0, 1.0, 2.0))),
        (point(2.0, f32::MAX), at(Vec3::new(0.0, 0.8, 0.0))),
        (point(2.0, 5.0), at(eye)),
        (point(2.0, 0.0), at(Vec3::new(2.0, 0.3, 0.0))),
        (point(2.0, f32::MAX / 2.0), at(Vec3::new(-2.0, 0.3, 0.0))),
        (spot(0.0), down(Vec3::new(1.5, 1.0, 1.0))),
        (spot(std::f32::consts::PI), down(Vec3::new(-1.5, 1.0, 1.0))),
    ];
    for (light, transform) in lights {
        scene.scene.spawn_light(light, transform);
    }
    for _ in 0..40 {
        scene.scene.spawn_light(point(1.5, 2.0), at(Vec3::new(0.5, 0.2, 2.5)));
    }
    // Past the cap: small lights over the floor, some dropped (with one warning).
    for i in 0..coal_engine::plan::MAX_LIGHTS {
        let p = Vec3::new((i % 64) as f32 * 0.2 - 6.4, 0.1, (i / 64) as f32 * 0.2 - 6.4);
        scene.scene.spawn_light(point(0.3, 0.2), at(p));
    }
    scene.update(0.0);
}

#[test]
fn hostile_lights_render_finite_images_on_both_paths() {
    let mut scene = floor_scene();
    hostile_lights(&mut scene);
    for path in ["path=forward", "path=deferred"] {
        for clusters in ["light_clusters=16x9x24", "light_clusters=off"] {
            let settings =
                coal_engine::settings::RenderSettings::from_assignments(&[path, clusters]).unwrap();
            let options = coal::headless::RenderOptions {
                size: (128, 96),
                format: vk::Format::R32G32B32A32_SFLOAT,
                validation: coal_vk::Validation::Required,
                check_finite: true,
                settings,
                ..Default::default()
            };
            // check_finite fails the render when any pass wrote a NaN or an infinity.
            let output = coal::headless::render_scene(&mut scene, &options)
                .unwrap_or_else(|e| panic!("{path} {clusters}: {e}"));
            common::assert_clean(&output.messages);
            let pixels = output.image.to_f32();
            assert!(pixels.iter().flatten().all(|v| v.is_finite()), "{path} {clusters}");
        }
    }
}
