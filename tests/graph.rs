//! `coal graph` and the executed pass list: passes exist only when the scene calls for them.

mod common;

use common::run::{assert_clean_run, assert_exit, coal};
use std::path::Path;

fn pass_names(args: &[&str]) -> Vec<String> {
    let mut full = vec!["graph", "--json"];
    full.extend_from_slice(args);
    let o = coal(&full);
    assert_exit(&o, 0, false);
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).expect("coal graph --json prints JSON");
    json["passes"]
        .as_array()
        .expect("passes")
        .iter()
        .map(|p| p["name"].as_str().unwrap().to_string())
        .collect()
}

#[test]
fn demo_graph_has_shadow_forward_post_and_output_passes() {
    let passes = pass_names(&[]);
    // Every light casts: the sun (map 0), the two point lamps (maps 1 and 2, a pass per cube face
    // that sees a caster, named "shadow K +x" and so on) and the spot light (map 3).
    let mut maps: Vec<&str> =
        passes.iter().filter(|p| p.starts_with("shadow ")).filter_map(|p| p.split(' ').nth(1)).collect();
    maps.dedup();
    assert_eq!(maps, ["0", "1", "2", "3"], "{passes:?}");
    for point_map in ["shadow 1 ", "shadow 2 "] {
        assert!(passes.iter().any(|p| p.starts_with(point_map)), "cube faces of {point_map}in {passes:?}");
    }
    for expected in ["forward", "bloom bright", "tonemap", "readback"] {
        assert!(passes.iter().any(|p| p == expected), "{expected} missing from {passes:?}");
    }
    // The light lists and the shadow maps come before the pass that reads them.
    let forward = passes.iter().position(|p| p == "forward").unwrap();
    assert_eq!(passes[..2], ["clear light grid", "light culling"], "{passes:?}");
    assert!(passes[2..forward].iter().all(|p| p.starts_with("shadow")), "then shadows: {passes:?}");
    assert_eq!(passes.last().map(String::as_str), Some("readback"));
}

#[test]
fn shadows_off_removes_every_shadow_pass() {
    let passes = pass_names(&["--set", "shadows=off"]);
    assert!(!passes.iter().any(|p| p.starts_with("shadow")), "{passes:?}");
    assert!(passes.iter().any(|p| p == "forward"));
}

#[test]
fn bloom_off_removes_the_bloom_chain() {
    let passes = pass_names(&["--set", "bloom=off"]);
    assert!(!passes.iter().any(|p| p.starts_with("bloom")), "{passes:?}");
    assert_eq!(
        pass_names(&["--set", "bloom=off", "--set", "shadows=off"]),
        ["clear light grid", "light culling", "forward", "tonemap", "readback"]
    );
}

#[test]
fn every_shadow_view_has_a_line_naming_its_light() {
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/scenes/shadow_spots16.scene.ron");
    let o = coal(&["graph", "--scene", scene.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    // Sixteen spot lights (lights 0 to 15, in scene order), each a pass of its own into the atlas.
    for light in 0..16 {
        let line = text.lines().find(|l| l.contains(&format!("[Shadow(light {light}, face 0)]")));
        let line = line.unwrap_or_else(|| panic!("no shadow view of light {light}:\n{text}"));
        assert!(line.contains("writes: shadow atlas(DepthAttachment)"), "{line}");
    }
    // The demo's sun shadows through a map of its own.
    let o = coal(&["graph"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("writes: sun shadow map(DepthAttachment)"), "{text}");
}

#[test]
fn shadow_faces_render_their_regions_only_into_kept_or_transient_maps() {
    let o = coal(&["graph"]);
    let text = String::from_utf8_lossy(&o.stdout);
    // Every face clears and draws its own region of the atlas, the sun its whole map.
    let faces: Vec<&str> = text.lines().filter(|l| l.contains(" [Shadow(")).collect();
    assert!(faces.len() >= 4, "{text}");
    for line in &faces {
        assert!(line.contains(": clear(1)/store in "), "{line}");
    }
    assert!(text.contains("sun shadow map: clear(1)/store in 0,0 2048x2048"), "{text}");
    assert!(text.contains("shadow maps: kept across frames (shadow_cache=on)"), "{text}");
    // Kept, a map comes in as the last frame left it; transient, with nothing in it.
    assert!(text.contains("shadow atlas: DepthSampled->DepthAttachment"), "{text}");
    let o = coal(&["graph", "--set", "shadow_cache=off"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("shadow maps: transient (shadow_cache=off)"), "{text}");
    assert!(text.contains("shadow atlas: undefined->DepthAttachment"), "{text}");
}

#[test]
fn a_frame_without_light_culling_says_why() {
    let o = coal(&["graph", "--set", "light_clusters=off"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains(
            "light culling [LightCull] culled: light_clusters=off: every pixel loops over every light"
        ),
        "{text}"
    );
    // One spot light needs no lists.
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/scenes/shadow_spot.scene.ron");
    let o = coal(&["graph", "--scene", scene.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains(
            "light culling [LightCull] culled: 1 point or spot light in view, fewer than 2: every pixel loops over it"
        ),
        "{text}"
    );
    // The demo's three point and spot lights are culled.
    assert_eq!(pass_names(&["--set", "bloom=off"])[..2], ["clear light grid", "light culling"]);
    // Sixteen spot lights are culled into clusters before anything shades.
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/scenes/shadow_spots16.scene.ron");
    let passes = pass_names(&["--scene", scene.to_str().unwrap(), "--set", "bloom=off"]);
    assert_eq!(passes[..2], ["clear light grid", "light culling"], "{passes:?}");
}

#[test]
fn text_output_lists_barriers_and_display_lists() {
    let o = coal(&["graph"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("barriers:"), "{text}");
    assert!(
        text.contains("DepthAttachment->DepthSampled"),
        "shadow maps are transitioned for sampling:\n{text}"
    );
    assert!(text.contains("display lists:"), "{text}");
}

#[test]
fn unknown_setting_is_a_clear_error() {
    let o = coal(&["graph", "--set", "shadow=off"]);
    assert_exit(&o, 2, false);
    assert!(String::from_utf8_lossy(&o.stderr).contains("unknown key 'shadow'"));
}

#[test]
fn culled_settings_render_under_validation() {
    for set in [
        ["--set", "shadows=off"],
        ["--set", "bloom=off"],
        ["--set", "tonemapper=agx"],
        ["--set", "blur=2"],
        ["--set", "grayscale=on"],
        ["--set", "path=deferred"],
        ["--set", "sky=on"],
    ] {
        let out = std::env::temp_dir().join(format!("coal-graph-{}-{}.png", std::process::id(), set[1]));
        let mut args = vec!["render", "--validate", "--size", "128x128", "--out", out.to_str().unwrap()];
        args.extend_from_slice(&set);
        let o = coal(&args);
        assert_clean_run(&o);
    }
}
