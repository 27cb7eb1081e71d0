//! The editor in a real window under Xvfb, driven with X input events (xdotool): a click in the
//! viewport selects the entity under the cursor, a gizmo drag moves it, Ctrl+Z moves it back,
//! the window is resized, Ctrl+Q quits; zero validation messages throughout. `coal edit --frames N
//! --screenshot` writes what the window shows, and a layer error makes it exit with status 3.

mod common;

use common::editor::{
    entity, focus_window, frames, point, quit_cleanly, settle, spawn_editor, spawn_with_the_lamp_selected,
    temp, wait_exit, wait_for, xdotool,
};
use common::run::{assert_clean_run, assert_exit};
use common::Xvfb;
use serde_json::Value;
use std::process::Command;
use std::time::Duration;

fn translation(r: &Value, name: &str) -> [f64; 3] {
    let t = &entity(r, name)["translation"];
    [t[0].as_f64().unwrap(), t[1].as_f64().unwrap(), t[2].as_f64().unwrap()]
}

fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

#[test]
fn click_selects_gizmo_drag_moves_undo_restores_resize_and_quit_without_validation_messages() {
    let xvfb = Xvfb::start("1280x800x24");
    let dir = temp("drive");
    let report = dir.join("report.json");
    let mut child = spawn_editor(&xvfb, &dir, &["--size", "1200x760"], &[]);
    let d = xvfb.display.as_str();
    let r = wait_for(&mut child, &report, 300, "the demo scene to load", |r| {
        r["loading"] == false && frames(r) >= 3 && r["entities"].as_array().is_some_and(|e| e.len() == 10)
    });
    let window = focus_window(d);

    // A click on the crate in the viewport selects it.
    let (x, y) = point(&entity(&r, "Crate")["bounds_centre"]);
    let (x, y) = (format!("{}", x.round()), format!("{}", y.round()));
    xdotool(d, &["mousemove", "--window", &window, &x, &y]);
    settle(&mut child, &report, 2);
    xdotool(d, &["click", "1"]);
    let r = wait_for(&mut child, &report, 60, "the crate to be selected", |r| r["selection"] == "Crate");
    let start = translation(&r, "Crate");
    assert_eq!(r["undo"], 0);

    // A drag on the translate gizmo's centre moves it in the view plane, as one undo step.
    let (gx, gy) = point(&entity(&r, "Crate")["screen"]);
    xdotool(d, &["mousemove", "--window", &window, &format!("{}", gx.round()), &format!("{}", gy.round())]);
    settle(&mut child, &report, 2);
    xdotool(d, &["mousedown", "1"]);
    settle(&mut child, &report, 2);
    for step in 1..=6 {
        let x = format!("{}", (gx + 12.0 * step as f64).round());
        xdotool(d, &["mousemove", "--window", &window, &x, &format!("{}", gy.round())]);
        settle(&mut child, &report, 1);
    }
    xdotool(d, &["mouseup", "1"]);
    let r = settle(&mut child, &report, 2);
    let moved = translation(&r, "Crate");
    assert!(distance(start, moved) > 0.05, "the gizmo drag moved the crate: {start:?} -> {moved:?}");
    assert_eq!(r["undo"], 1, "one drag, one undo step: {r}");
    assert_eq!(r["selection"], "Crate");
    assert_eq!(r["dirty"], true);

    // Ctrl+Z puts it back.
    xdotool(d, &["key", "ctrl+z"]);
    let r = wait_for(&mut child, &report, 60, "undo", |r| r["undo"] == 0);
    let back = translation(&r, "Crate");
    assert!(distance(start, back) < 1e-4, "{start:?} -> {back:?}");
    assert_eq!(r["dirty"], false);

    // A resize: the swapchain and the viewport follow.
    let viewport = r["viewport"].clone();
    xdotool(d, &["windowsize", &window, "1000", "700"]);
    let r =
        wait_for(&mut child, &report, 60, "the resize", |r| r["window"][0] == 1000 && r["window"][1] == 700);
    let r = {
        let _ = r;
        settle(&mut child, &report, 3)
    };
    assert_ne!(r["viewport"], viewport, "the viewport panel follows the window");

    // Ctrl+Q quits (no unsaved changes, so no prompt).
    xdotool(d, &["mousemove", "--window", &window, "600", "300"]);
    xdotool(d, &["key", "ctrl+q"]);
    let out = wait_exit(child, 60, "Ctrl+Q");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_clean_run(&out);
    assert!(stdout.contains(", 0 validation errors, 0 warnings"), "stdout: {stdout}\nstderr: {stderr}");
    assert!(dir.join("config/editor-layout.ron").exists(), "the layout is remembered");
    assert!(!dir.join("config/recovery.scene.ron").exists(), "a clean exit leaves no recovery file");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn edit_frames_screenshot_writes_the_window_with_panels_and_the_lit_viewport() {
    let xvfb = Xvfb::start("1280x800x24");
    let dir = temp("shot");
    let shot = dir.join("editor.png");
    let out = Command::new(env!("CARGO_BIN_EXE_coal"))
        .args(["edit", "--validate", "--frames", "4", "--size", "960x600", "--config-dir"])
        .arg(dir.join("config"))
        .arg("--screenshot")
        .arg(&shot)
        .env("DISPLAY", &xvfb.display)
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .expect("run coal edit");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_clean_run(&out);
    assert!(stdout.contains("edited for 4 frames, 0 validation errors, 0 warnings"), "{stdout}\n{stderr}");
    let image = image::open(&shot).expect("the screenshot").to_rgb8();
    assert_eq!(image.dimensions(), (960, 600));
    // The panels are dark grey; the viewport in the middle shows the lit scene: many distinct,
    // brighter colours there.
    let mut colours = std::collections::HashSet::new();
    let mut bright = 0;
    for y in 150..400 {
        for x in 300..650 {
            let p = image.get_pixel(x, y).0;
            colours.insert(p.map(|c| c / 8));
            bright += (p.iter().map(|&c| c as u32).sum::<u32>() > 300) as u32;
        }
    }
    assert!(colours.len() > 50, "the viewport shows a rendered scene ({} colours)", colours.len());
    assert!(bright > 5000, "the lit ground is bright ({bright} bright pixels)");
    let corner = image.get_pixel(5, 5).0;
    assert!(corner.iter().all(|&c| c < 80), "the menu bar is dark: {corner:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_validation_error_makes_coal_edit_exit_with_status_3() {
    let xvfb = Xvfb::start("1280x800x24");
    let dir = temp("invalid");
    let out = Command::new(env!("CARGO_BIN_EXE_coal"))
        .args(["edit", "--validate", "--frames", "2", "--size", "640x400", "--config-dir"])
        .arg(dir.join("config"))
        // The tests build coal-vk with its test hooks: this makes one invalid call at start-up.
        .env("COAL_TEST_INVALID_CALL", "1")
        .env("DISPLAY", &xvfb.display)
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .expect("run coal edit");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_exit(&out, 3, true);
    assert!(stderr.contains("VUID-VkSamplerCreateInfo-anisotropy"), "the error is named: {stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_idle_editor_draws_nothing_until_input_comes() {
    let xvfb = Xvfb::start("1280x800x24");
    let dir = temp("idle");
    let report = dir.join("report.json");
    let mut child = spawn_editor(&xvfb, &dir, &["--size", "1280x800"], &[]);
    let d = xvfb.display.as_str();
    // Once the last frames after loading are drawn, the editor says it is idle, and then
    // nothing happens: no frame for seconds.
    let r = wait_for(&mut child, &report, 300, "the loaded editor to go idle", |r| {
        r["loading"] == false && r["idle"] == true
    });
    let idle = frames(&r);
    std::thread::sleep(Duration::from_secs(3));
    let r = common::editor::read_report(&report).unwrap();
    assert_eq!((frames(&r), r["idle"].clone()), (idle, true.into()), "an idle editor draws no frames");
    // Moving the pointer over the viewport is input: the editor draws again, then rests.
    let window = xdotool(d, &["search", "--name", "Coal$"]).lines().next().unwrap().to_string();
    xdotool(d, &["mousemove", "--window", &window, "600", "300"]);
    let r = wait_for(&mut child, &report, 60, "frames for the input, then rest", |r| {
        frames(r) > idle && r["idle"] == true
    });
    assert!(
        frames(&r) - idle <= 20,
        "a pointer move draws a few frames, not a stream: {idle} -> {}",
        frames(&r)
    );
    focus_window(d);
    quit_cleanly(d, child);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_drag_on_a_field_that_ends_where_it_started_leaves_no_undo_step() {
    let xvfb = Xvfb::start("1280x800x24");
    let dir = temp("no-change-drag");
    let (mut child, report, r) = spawn_with_the_lamp_selected(&xvfb, &dir);
    let d = xvfb.display.as_str();
    let window = focus_window(d);
    let start = entity(&r, "Warm lamp")["intensity"].as_f64().unwrap();
    let (x, y) = point(&r["widgets"]["light.intensity"]);
    let at = |dx: f64| [format!("{}", (x + dx).round()), format!("{}", y.round())];
    let [px, py] = at(0.0);
    xdotool(d, &["mousemove", "--window", &window, &px, &py]);
    settle(&mut child, &report, 2);
    xdotool(d, &["mousedown", "1"]);
    settle(&mut child, &report, 2);
    let mut seen = Vec::new();
    for step in [1.0, 2.0, 3.0, 2.0, 1.0, 0.0] {
        let [mx, my] = at(10.0 * step);
        xdotool(d, &["mousemove", "--window", &window, &mx, &my]);
        let r = settle(&mut child, &report, 2);
        seen.push(entity(&r, "Warm lamp")["intensity"].as_f64().unwrap());
    }
    assert!(
        seen.iter().any(|&i| (i - start).abs() > 1e-3),
        "the drag changed the field on the way: {seen:?}"
    );
    xdotool(d, &["mouseup", "1"]);
    let r = settle(&mut child, &report, 2);
    let end = entity(&r, "Warm lamp")["intensity"].as_f64().unwrap();
    assert!((end - start).abs() < 1e-4, "back where it started: {start} -> {seen:?} -> {end}");
    assert_eq!((r["undo"].clone(), r["dirty"].clone()), (0.into(), false.into()), "no undo step: {seen:?}");
    quit_cleanly(d, child);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn turning_shadows_off_empties_the_shadow_map_panel_and_on_brings_the_maps_back() {
    let xvfb = Xvfb::start("1280x800x24");
    let dir = temp("shadows-off");
    let report = dir.join("report.json");
    let mut child = spawn_editor(&xvfb, &dir, &["--size", "1280x800"], &[]);
    let d = xvfb.display.as_str();
    // The sun's map and the atlas, holding the demo's four shadow-casting lights.
    let shown = |r: &Value| r["shadow_maps"] == 2 && r["shadow_lights"] == 4;
    let r = wait_for(&mut child, &report, 300, "the demo's four shadow views in the panel", |r| {
        shown(r) && r["widgets"]["shadows.enabled"].is_array()
    });
    let window = focus_window(d);
    common::editor::click_at(d, &window, point(&r["widgets"]["shadows.enabled"]));
    let r = wait_for(&mut child, &report, 60, "the panel to empty", |r| r["shadow_maps"] == 0);
    assert_eq!(r["dirty"], true, "a settings change is an unsaved change");
    // On again: the maps come back, and the settings are as saved.
    common::editor::click_at(d, &window, point(&r["widgets"]["shadows.enabled"]));
    wait_for(&mut child, &report, 60, "the maps back", |r| shown(r) && r["dirty"] == false);
    quit_cleanly(d, child);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The report's camera eye and fly speed.
fn camera(r: &Value) -> ([f64; 3], f64) {
    let e = &r["camera"]["eye"];
    (
        [e[0].as_f64().unwrap(), e[1].as_f64().unwrap(), e[2].as_f64().unwrap()],
        r["camera"]["fly_speed"].as_f64().unwrap(),
    )
}

#[test]
fn the_wheel_sets_the_fly_speed_while_flying_and_the_camera_is_the_users_across_restarts() {
    let xvfb = Xvfb::start("1280x800x24");
    let dir = temp("camera");
    let report = dir.join("report.json");
    let idle = |r: &Value| r["loading"] == false && r["idle"] == true;
    let mut child = spawn_editor(&xvfb, &dir, &["--size", "1280x800"], &[]);
    let d = xvfb.display.as_str();
    wait_for(&mut child, &report, 300, "the loaded editor to rest", idle);
    let window = focus_window(d);
    xdotool(d, &["mousemove", "--window", &window, "600", "300"]);
    settle(&mut child, &report, 2);
    let r = wait_for(&mut child, &report, 60, "the pointer over the viewport", idle);
    let (eye, speed) = camera(&r);
    // Right button held: flying; the wheel makes it faster and does not zoom.
    xdotool(d, &["mousedown", "3"]);
    settle(&mut child, &report, 2);
    for _ in 0..3 {
        xdotool(d, &["click", "4"]);
    }
    settle(&mut child, &report, 2);
    let r = wait_for(&mut child, &report, 60, "the wheel's smoothing to end", idle);
    xdotool(d, &["mouseup", "3"]);
    let (flown_eye, faster) = camera(&r);
    assert!(faster > speed * 1.5, "three steps up: {speed} -> {faster}");
    assert!(distance(eye, flown_eye) < 1e-3, "no zoom while flying: {eye:?} -> {flown_eye:?}");
    // Without the button the wheel zooms, and the fly speed stays.
    settle(&mut child, &report, 2);
    xdotool(d, &["click", "4"]);
    xdotool(d, &["click", "4"]);
    let r = wait_for(&mut child, &report, 60, "the zoom", |r| idle(r) && distance(camera(r).0, eye) > 1e-2);
    let (zoomed, kept) = camera(&r);
    assert_eq!(kept, faster);
    quit_cleanly(d, child);
    assert!(dir.join("config/editor-cameras.ron").exists(), "kept in the user's settings folder");

    // The next session on the same scene starts from that camera.
    let mut child = spawn_editor(&xvfb, &dir, &["--size", "1280x800"], &[]);
    let r =
        wait_for(&mut child, &report, 300, "the editor again", |r| idle(r) && r["frames"].as_u64() > Some(0));
    let (again, speed_again) = camera(&r);
    assert!(distance(again, zoomed) < 1e-3, "{zoomed:?} -> {again:?}");
    assert_eq!(speed_again, faster);
    focus_window(d);
    quit_cleanly(d, child);
    let _ = std::fs::remove_dir_all(&dir);
}

/// How far the report's panel `tab` reaches past its right edge (points; negative: it fits).
fn overflow(r: &Value, tab: &str) -> f64 {
    r["overflow"][tab].as_f64().unwrap_or_else(|| panic!("no {tab} in {}", r["overflow"]))
}

#[test]
fn the_default_layout_fits_1280x800_keeps_through_resizes_and_comes_back_from_the_menu() {
    let xvfb = Xvfb::start("1280x800x24");
    let dir = temp("layout");
    let (mut child, report, r) = spawn_with_the_lamp_selected(&xvfb, &dir);
    let d = xvfb.display.as_str();
    let idle = |r: &Value| r["idle"] == true;
    let r = if idle(&r) { r } else { wait_for(&mut child, &report, 60, "rest", idle) };
    for tab in ["Inspector", "Scene", "Shadow maps"] {
        assert!(overflow(&r, tab) <= 0.0, "{tab} is cut off at 1280x800: {}", r["overflow"]);
    }
    let viewport = r["viewport"].clone();
    let window = focus_window(d);
    // Smaller and back: the panels are where they were.
    xdotool(d, &["windowsize", &window, "1000", "700"]);
    wait_for(&mut child, &report, 60, "the smaller window", |r| r["window"][0] == 1000 && idle(r));
    xdotool(d, &["windowsize", &window, "1280", "800"]);
    let r = wait_for(&mut child, &report, 60, "the window back", |r| r["window"][0] == 1280 && idle(r));
    assert_eq!(r["viewport"], viewport, "the layout survives resizes");
    assert!(overflow(&r, "Inspector") <= 0.0);
    // Dragging the viewport's right edge squeezes the inspector until it is cut off...
    // The separator lies just right of the viewport panel's image (its frame, then the gap).
    let edge = r["viewport"][0].as_f64().unwrap() + r["viewport"][2].as_f64().unwrap() + 5.0;
    let y = r["viewport"][1].as_f64().unwrap() + 200.0;
    xdotool(d, &["mousemove", "--window", &window, &format!("{}", edge.round()), &format!("{}", y.round())]);
    settle(&mut child, &report, 2);
    xdotool(d, &["mousedown", "1"]);
    settle(&mut child, &report, 2);
    for x in [1000.0, 1100.0, 1180.0] {
        xdotool(d, &["mousemove", "--window", &window, &format!("{x}"), &format!("{}", y.round())]);
        settle(&mut child, &report, 2);
    }
    xdotool(d, &["mouseup", "1"]);
    let r = wait_for(&mut child, &report, 60, "the narrow inspector", |r| {
        idle(r) && overflow(r, "Inspector") > 0.0
    });
    // ... and Window > Reset layout puts everything back.
    common::editor::click_at(d, &window, point(&r["widgets"]["menu.window"]));
    let r = wait_for(&mut child, &report, 60, "the Window menu", |r| {
        r["widgets"]["menu.reset_layout"].is_array()
    });
    common::editor::click_at(d, &window, point(&r["widgets"]["menu.reset_layout"]));
    let r = wait_for(&mut child, &report, 60, "the default layout", |r| idle(r) && r["viewport"] == viewport);
    assert!(overflow(&r, "Inspector") <= 0.0, "{}", r["overflow"]);
    quit_cleanly(d, child);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_default_layout_fits_1920x1080() {
    let xvfb = Xvfb::start("1920x1080x24");
    let dir = temp("layout-1080");
    let (mut child, report, _) = common::editor::spawn_with_the_lamp_selected_at(&xvfb, &dir, "1920x1080");
    let r = wait_for(&mut child, &report, 60, "rest", |r| r["idle"] == true && r["window"][0] == 1920);
    for tab in ["Inspector", "Scene", "Shadow maps"] {
        assert!(overflow(&r, tab) <= 0.0, "{tab} is cut off at 1920x1080: {}", r["overflow"]);
    }
    focus_window(xvfb.display.as_str());
    quit_cleanly(xvfb.display.as_str(), child);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_click_on_a_lights_icon_selects_the_light() {
    let xvfb = Xvfb::start("1280x800x24");
    let dir = temp("light-icon");
    let report = dir.join("report.json");
    let mut child = spawn_editor(&xvfb, &dir, &["--size", "1280x800"], &[]);
    let d = xvfb.display.as_str();
    let r = wait_for(&mut child, &report, 300, "the loaded editor", |r| {
        r["loading"] == false && r["idle"] == true && r["entities"].as_array().is_some_and(|e| e.len() == 10)
    });
    assert_eq!(r["selection"], Value::Null);
    let window = focus_window(d);
    for name in ["Warm lamp", "Cool lamp"] {
        let at = point(&entity(&r, name)["screen"]);
        common::editor::click_at(d, &window, at);
        wait_for(&mut child, &report, 60, &format!("{name} selected by its icon"), |r| {
            r["selection"] == name
        });
    }
    quit_cleanly(d, child);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_axis_widget_looks_from_above_and_a_second_click_from_below() {
    let xvfb = Xvfb::start("1280x800x24");
    let dir = temp("axis-widget");
    let report = dir.join("report.json");
    let mut child = spawn_editor(&xvfb, &dir, &["--size", "1280x800"], &[]);
    let d = xvfb.display.as_str();
    let idle = |r: &Value| r["loading"] == false && r["idle"] == true && r["widgets"]["axis.+y"].is_array();
    let r = wait_for(&mut child, &report, 300, "the loaded editor", idle);
    let window = focus_window(d);
    let view_dir = |r: &Value| {
        let (e, t) = (&r["camera"]["eye"], &r["camera"]["target"]);
        let d: Vec<f64> = (0..3).map(|i| e[i].as_f64().unwrap() - t[i].as_f64().unwrap()).collect();
        let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        [d[0] / n, d[1] / n, d[2] / n]
    };
    common::editor::click_at(d, &window, point(&r["widgets"]["axis.+y"]));
    let r = wait_for(&mut child, &report, 60, "the view from above", |r| idle(r) && view_dir(r)[1] > 0.99);
    assert_eq!(r["selection"], Value::Null, "a click on the widget picks nothing");
    common::editor::click_at(d, &window, point(&r["widgets"]["axis.+y"]));
    wait_for(&mut child, &report, 60, "the view from below", |r| idle(r) && view_dir(r)[1] < -0.99);
    quit_cleanly(d, child);
    let _ = std::fs::remove_dir_all(&dir);
}
