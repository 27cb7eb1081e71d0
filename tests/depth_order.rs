//! Depth shared across passes: an opaque cube in front of a larger half-transparent box stays
//! opaque, on both render paths, with the sky on and off. The transparent pass must test the
//! opaque depth that the forward or G-buffer pass wrote, even after the sky or the deferred
//! lighting pass sampled it in between.

mod common;

use coal::headless::load_scene;
use coal_vk::vk;
use std::path::Path;

const SIZE: u32 = 64;
const SCENE: &str = "tests/data/behind_glass.scene.ron";
/// The box's placement in the scene, and one behind the camera (culled: no box).
const BOX_AT: &str = "translation: (0.0, 0.0, -2.0)";
const BOX_GONE: &str = "translation: (0.0, 0.0, 500.0)";

/// RGBA8 pixels of the scene, with the box moved out of view if `without_box`.
fn render(set: &[&str], without_box: bool) -> Vec<u8> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(SCENE);
    let text = std::fs::read_to_string(&path).expect("scene file");
    assert!(text.contains(BOX_AT), "{SCENE}: the box moved; update BOX_AT");
    let text = if without_box { text.replace(BOX_AT, BOX_GONE) } else { text };
    let copy = std::env::temp_dir().join(format!(
        "coal-depth-order-{}-{}.scene.ron",
        std::process::id(),
        set.join("-")
    ));
    std::fs::write(&copy, text).expect("temporary scene");
    let mut scene = load_scene(None, Some(&copy)).expect("scene loads");
    let _ = std::fs::remove_file(&copy);
    let output = common::render_validated_with(&mut scene, (SIZE, SIZE), vk::Format::R8G8B8A8_SRGB, set);
    output.image.to_rgba8()
}

/// The largest channel difference between the two images over the pixels in `xs` x `ys`.
fn max_difference(a: &[u8], b: &[u8], xs: std::ops::Range<u32>, ys: std::ops::Range<u32>) -> u8 {
    let mut worst = 0;
    for y in ys {
        for x in xs.clone() {
            let i = ((y * SIZE + x) * 4) as usize;
            for c in 0..3 {
                worst = worst.max(a[i + c].abs_diff(b[i + c]));
            }
        }
    }
    worst
}

fn check(set: &[&str]) {
    let with_box = render(set, false);
    let without = render(set, true);
    // The cube covers about 16 pixels around the centre; its middle must not see the box.
    let centre = SIZE / 2 - 3..SIZE / 2 + 3;
    let on_cube = max_difference(&with_box, &without, centre.clone(), centre.clone());
    assert!(on_cube <= 1, "{set:?}: the box behind the cube shows through it (difference {on_cube})");
    // Left of the cube the box is in view: proof that the box is drawn at all.
    let beside = max_difference(&with_box, &without, 14..18, centre);
    assert!(beside > 20, "{set:?}: the transparent box is not drawn beside the cube (difference {beside})");
}

#[test]
fn opaque_cube_stays_opaque_in_front_of_a_transparent_box_forward() {
    check(&["path=forward", "sky=off"]);
}

#[test]
fn opaque_cube_stays_opaque_in_front_of_a_transparent_box_forward_with_sky() {
    check(&["path=forward", "sky=on"]);
}

#[test]
fn opaque_cube_stays_opaque_in_front_of_a_transparent_box_deferred() {
    check(&["path=deferred", "sky=off"]);
}

#[test]
fn opaque_cube_stays_opaque_in_front_of_a_transparent_box_deferred_with_sky() {
    check(&["path=deferred", "sky=on"]);
}
