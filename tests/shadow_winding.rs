//! Culling front faces in shadow maps (a light's `cull_front_faces`) keeps the back of closed
//! casters in the map, so a cube's lit faces stay free of acne even with no depth bias at all,
//! and a mirrored caster (a negative scale) casts the shadow of the one it mirrors: the shadow
//! pass gets the winding right for the light's projection (clip y up, unlike the camera's) and
//! follows the display list's mirrored draws, as the camera passes do.

mod common;

use coal::headless::load_scene;
use coal_vk::vk;

const SIZE: u32 = 96;

/// The cube is symmetric under a mirror in x: the scale (-1, 1, 1) changes only its winding.
/// `biased` gives the map Coal's default constant and slope bias, else none.
fn scene(scale_x: f32, biased: bool) -> String {
    let (constant, slope) = if biased { (1.0, 1.5) } else { (0.0, 0.0) };
    format!(
        "(version: 1,
          environment: (sky_ambient: (0.1, 0.1, 0.1), ground_ambient: (0.05, 0.05, 0.05), background: (0.0, 0.0, 0.0)),
          entities: [
            (id: 0, transform: (translation: (0.0, 2.0, 4.0), rotation: (-0.2, 0.0, 0.0, 0.98)),
             camera: Some((fov_y_degrees: 40.0, near: 0.05))),
            (id: 1, transform: (scale: (6.0, 1.0, 6.0)),
             render: Some((model: Plane, material: Some((base_color: (0.7, 0.7, 0.7, 1.0))), casts_shadows: false))),
            (id: 2, transform: (translation: (0.0, 0.6, 0.0), rotation: (0.0, 0.3827, 0.0, 0.9239),
                                scale: ({scale_x}, 1.0, 1.0)),
             render: Some((model: Cube, material: Some((base_color: (0.8, 0.3, 0.2, 1.0)))))),
            (id: 3, transform: (translation: (-2.5, 3.0, 1.5), rotation: (-0.38, -0.45, -0.2, 0.78)),
             light: Some((kind: Spot, color: (1.0, 1.0, 1.0), intensity: 30.0, range: 20.0,
                          inner_cone_degrees: 35.0, outer_cone_degrees: 45.0, casts_shadows: true,
                          shadow: Some((resolution: 512, constant_bias: {constant}, slope_bias: {slope},
                                        normal_offset: 0.0, filter: Hardware2x2, cull_front_faces: true))))),
          ])"
    )
}

fn render(scale_x: f32, biased: bool) -> Vec<u8> {
    // Tests run in parallel and two render the same scene: each file is its own.
    static RENDERS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = RENDERS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let name = format!("coal-shadow-winding-{}-{n}.scene.ron", std::process::id());
    let path = std::env::temp_dir().join(name);
    std::fs::write(&path, scene(scale_x, biased)).expect("temporary scene");
    let mut loaded = load_scene(None, Some(&path)).expect("scene loads");
    let _ = std::fs::remove_file(&path);
    common::render_validated(&mut loaded, (SIZE, SIZE), vk::Format::R8G8B8A8_SRGB).image.to_rgba8()
}

#[test]
fn with_front_faces_culled_a_map_without_bias_shows_no_acne() {
    let (unbiased, biased) = (render(1.0, false), render(1.0, true));
    let differing = common::fraction_differing(&unbiased, &biased, 4);
    assert!(
        differing < 0.01,
        "{:.2}% of pixels differ: the map kept the lit faces (acne)",
        differing * 100.0
    );
}

#[test]
fn a_mirrored_caster_shadows_like_the_one_it_mirrors_when_front_faces_are_culled() {
    let (plain, mirrored) = (render(1.0, false), render(-1.0, false));
    let differing = common::fraction_differing(&plain, &mirrored, 4);
    assert!(
        differing < 0.002,
        "{:.2}% of pixels differ: the mirrored cube's map kept its lit faces",
        differing * 100.0
    );
}
