//! The viewport's tools in a real editor window under Xvfb: the ground grid (a pass of the
//! frame's graph, on by default in the editor and gone with `grid=off`) and the axis widget's
//! perspective/orthographic toggle.

mod common;

use common::run::assert_clean_run;
use common::Xvfb;
use std::path::Path;
use std::process::Command;

/// `coal edit --empty` for a few frames at 960x600, screenshotted; `set` as `--set`s.
fn empty_editor_screenshot(xvfb: &Xvfb, dir: &Path, set: &[&str]) -> image::RgbImage {
    let shot = dir.join("editor.png");
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_coal"));
    cmd.args(["edit", "--validate", "--empty", "--frames", "4", "--size", "960x600", "--config-dir"])
        .arg(dir.join("config"))
        .arg("--screenshot")
        .arg(&shot);
    for s in set {
        cmd.args(["--set", s]);
    }
    let out =
        cmd.env("DISPLAY", &xvfb.display).env_remove("WAYLAND_DISPLAY").output().expect("run coal edit");
    assert_clean_run(&out);
    image::open(&shot).expect("the screenshot").to_rgb8()
}

/// Pixels of the viewport's middle (below and left of the axis widget) that are the grid's red
/// X axis or blue Z axis.
fn axis_pixels(image: &image::RgbImage) -> (u32, u32) {
    let (mut red, mut blue) = (0, 0);
    for y in 160..400 {
        for x in 190..600 {
            let [r, g, b] = image.get_pixel(x, y).0.map(i32::from);
            red += (r > g + 60 && r > b + 60) as u32;
            blue += (b > r + 60 && b > g + 40) as u32;
        }
    }
    (red, blue)
}

#[test]
fn an_empty_scene_shows_the_ground_grid_with_its_axes_and_grid_off_takes_it_away() {
    let xvfb = Xvfb::start("1280x800x24");
    let dir = common::editor::temp("grid");
    let on = empty_editor_screenshot(&xvfb, &dir, &[]);
    let (red, blue) = axis_pixels(&on);
    assert!(red > 40 && blue > 40, "the X and Z axes are drawn: {red} red, {blue} blue pixels");
    // Grey lines: many pixels brighter than the dark background.
    let lit = (160..400)
        .flat_map(|y| (190..600).map(move |x| (x, y)))
        .filter(|&(x, y)| on.get_pixel(x, y).0.iter().map(|&c| c as u32).sum::<u32>() > 150);
    assert!(lit.count() > 400, "the grid's lines are drawn");
    let off = empty_editor_screenshot(&xvfb, &dir, &["grid=off"]);
    assert_eq!(axis_pixels(&off), (0, 0), "grid=off draws no grid");
    let _ = std::fs::remove_dir_all(&dir);
}

/// How many grid lines a column of the viewport crosses between rows `ys`: rises from the dark
/// background to a line.
fn crossings(image: &image::RgbImage, x: u32, ys: std::ops::Range<u32>) -> u32 {
    let bright = |y| image.get_pixel(x, y).0.iter().map(|&c| c as u32).sum::<u32>() > 140;
    ys.clone().zip(ys.skip(1)).filter(|&(a, b)| !bright(a) && bright(b)).count() as u32
}

#[test]
fn the_axis_widgets_switch_makes_the_view_orthographic_kept_across_restarts_and_the_grid_loses_its_perspective(
) {
    let xvfb = Xvfb::start("1280x800x24");
    let dir = common::editor::temp("ortho");
    let scene = dir.join("empty.scene.ron");
    std::fs::write(&scene, "(version: 2, entities: [])\n").unwrap();
    let scene_arg = scene.to_str().unwrap();
    let shot = |dir: &Path| {
        let out = Command::new(env!("CARGO_BIN_EXE_coal"))
            .args(["edit", "--validate", scene_arg, "--frames", "4", "--size", "960x600", "--config-dir"])
            .arg(dir.join("config"))
            .arg("--screenshot")
            .arg(dir.join("shot.png"))
            .env("DISPLAY", &xvfb.display)
            .env_remove("WAYLAND_DISPLAY")
            .output()
            .expect("run coal edit");
        assert_clean_run(&out);
        image::open(dir.join("shot.png")).expect("the screenshot").to_rgb8()
    };
    // Perspective: lines far away (near the top) are closer together than near ones.
    let persp = shot(&dir);
    let (far, near) = (crossings(&persp, 300, 130..230), crossings(&persp, 300, 290..390));
    assert!(far > near * 3 / 2, "perspective foreshortens: {far} far, {near} near crossings");

    // The switch, in a window driven with the mouse.
    let report = dir.join("report.json");
    let mut child = common::editor::spawn_editor(&xvfb, &dir, &["--size", "960x600", scene_arg], &[]);
    let idle = |r: &serde_json::Value| r["loading"] == false && r["idle"] == true;
    let r = common::editor::wait_for(&mut child, &report, 300, "the editor", idle);
    assert_eq!(r["camera"]["orthographic"], false);
    let d = xvfb.display.as_str();
    let window = common::editor::focus_window(d);
    common::editor::click_at(d, &window, common::editor::point(&r["widgets"]["axis.projection"]));
    common::editor::wait_for(&mut child, &report, 60, "the orthographic view", |r| {
        idle(r) && r["camera"]["orthographic"] == true
    });
    common::editor::quit_cleanly(d, child);

    // Kept with the user's camera for this scene: the next start renders it orthographic, and
    // the grid's lines are as far apart at the top of the view as at the bottom.
    let ortho = shot(&dir);
    let (far, near) = (crossings(&ortho, 300, 130..230), crossings(&ortho, 300, 290..390));
    assert!(near > 0 && far * 4 <= near * 5 && near * 4 <= far * 5, "orthographic: {far} far, {near} near");
    let _ = std::fs::remove_dir_all(&dir);
}
