//! Live reload in a real editor window under Xvfb, with the validation layer on: a shader edit
//! that breaks and then fixes a pipeline, and a scene file and its texture changed by another
//! program, with and without unsaved edits. Every wait is on the editor's `--report` file.

mod common;

use common::editor::{click_at, focus_window, frames, point, quit_cleanly, settle, temp, wait_for, xdotool};
use common::Xvfb;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

/// `coal edit --validate` on `xvfb`, run in `dir` (where F12 writes its screenshots), with its
/// config and report there.
fn spawn_in(xvfb: &Xvfb, dir: &Path, args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_coal"))
        .args(["edit", "--validate", "--config-dir"])
        .arg(dir.join("config"))
        .arg("--report")
        .arg(dir.join("report.json"))
        .args(args)
        .current_dir(dir)
        .env("DISPLAY", &xvfb.display)
        .env_remove("WAYLAND_DISPLAY")
        .env_remove("COAL_SHADER_DIR")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run coal edit")
}

fn reloads(r: &Value, key: &str) -> u64 {
    r["reloads"][key].as_u64().unwrap_or(0)
}

fn console_errors(r: &Value) -> String {
    r["console_errors"].to_string()
}

/// Replaces `tonemap.frag`'s output line (its line 10) with `line`.
fn tonemap_with(dir: &Path, line: &str) {
    let path = dir.join("tonemap.frag");
    let text = std::fs::read_to_string(&path).unwrap();
    let lines: Vec<String> = text
        .lines()
        .map(
            |l| if l.trim_start().starts_with("out_color =") { format!("    {line}") } else { l.to_string() },
        )
        .collect();
    assert_eq!(lines[9].trim(), line, "the output is line 10");
    // As an editor saves: a temporary file renamed over the old one.
    std::fs::write(dir.join("tonemap.frag.tmp~"), lines.join("\n") + "\n").unwrap();
    std::fs::rename(dir.join("tonemap.frag.tmp~"), &path).unwrap();
}

/// Clicks the report's widget `name` once the pointer has rested over it for a few frames (the
/// modal has settled its layout, and egui has seen the hover). Each move is input, so the idle
/// editor draws the frames waited for.
fn click_widget(d: &str, window: &str, child: &mut Child, report: &Path, name: &str) {
    let mut r = common::editor::read_report(report).expect("a report");
    for nudge in [1.0, 0.0] {
        let (x, y) = point(&r["widgets"][name]);
        let (x, y) = (format!("{}", (x + nudge).round()), format!("{}", y.round()));
        xdotool(d, &["mousemove", "--window", window, &x, &y]);
        r = settle(child, report, 2);
    }
    click_at(d, window, point(&r["widgets"][name]));
}

/// The newest F12 screenshot in `dir`.
fn screenshot(dir: &Path) -> Option<PathBuf> {
    let shots = std::fs::read_dir(dir).ok()?.filter_map(|e| e.ok().map(|e| e.path()));
    shots.filter(|p| p.to_string_lossy().contains("coal-screenshot-")).max()
}

#[test]
fn a_shader_edit_that_breaks_and_then_fixes_tonemapping_keeps_drawing_then_rebuilds_the_pipeline() {
    let xvfb = Xvfb::start("1280x800x24");
    let dir = temp("live-shaders");
    let shaders = dir.join("shaders");
    std::fs::create_dir_all(&shaders).unwrap();
    for entry in std::fs::read_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders-glsl")).unwrap() {
        let path = entry.unwrap().path();
        std::fs::copy(&path, shaders.join(path.file_name().unwrap())).unwrap();
    }
    let report = dir.join("report.json");
    let shader_arg = shaders.display().to_string();
    let mut child = spawn_in(&xvfb, &dir, &["--size", "960x600", "--shader-dir", &shader_arg]);
    let d = xvfb.display.as_str();
    let r = wait_for(&mut child, &report, 300, "the demo scene, idle", |r| {
        r["loading"] == false && frames(r) >= 3 && r["idle"] == true
    });
    let window = focus_window(d);
    let before = frames(&r);

    // Broken: the console names the file and line, and the viewport still draws (old pipeline).
    tonemap_with(&shaders, "out_color = vec4(not_declared_anywhere, 1.0);");
    let r = wait_for(&mut child, &report, 120, "the compile error", |r| reloads(r, "failed") == 1);
    let errors = console_errors(&r);
    assert!(errors.contains("tonemap.frag:10:") && errors.contains("not_declared_anywhere"), "{errors}");
    assert_eq!(reloads(&r, "shaders"), 0);
    assert!(frames(&r) > before, "the reload woke the idle editor and it drew");
    xdotool(d, &["mousemove", "--window", &window, "480", "300"]);
    let r = settle(&mut child, &report, 3);
    assert_eq!(reloads(&r, "failed"), 1, "frames go on with the old pipeline");

    // Fixed, with a tonemapper that writes magenta: the pipeline is rebuilt and the viewport shows it.
    tonemap_with(&shaders, "out_color = vec4(1.0, 0.0, 1.0, 1.0);");
    let r = wait_for(&mut child, &report, 120, "the rebuilt pipeline", |r| reloads(r, "shaders") == 1);
    assert!(reloads(&r, "pipelines") >= 1, "{}", r["reloads"]);
    wait_for(&mut child, &report, 60, "idle again", |r| r["idle"] == true);
    xdotool(d, &["key", "F12"]);
    let shot = {
        let start = std::time::Instant::now();
        loop {
            settle(&mut child, &report, 1);
            if let Some(shot) = screenshot(&dir).filter(|p| image::open(p).is_ok()) {
                break shot;
            }
            assert!(start.elapsed().as_secs() < 120, "F12 wrote no screenshot");
            xdotool(d, &["key", "F12"]);
        }
    };
    let image = image::open(&shot).unwrap().to_rgb8();
    let (x, y, w, h) = {
        let v = &r["viewport"];
        (v[0].as_f64().unwrap(), v[1].as_f64().unwrap(), v[2].as_f64().unwrap(), v[3].as_f64().unwrap())
    };
    // A few points across the viewport (an icon or the axis widget may cover one).
    let samples: Vec<[u8; 3]> = [(0.3, 0.3), (0.5, 0.5), (0.7, 0.6), (0.4, 0.8), (0.6, 0.2)]
        .iter()
        .map(|(fx, fy)| image.get_pixel((x + w * fx) as u32, (y + h * fy) as u32).0)
        .collect();
    let magenta = samples.iter().filter(|p| p[0] > 200 && p[1] < 60 && p[2] > 200).count();
    assert!(magenta >= 4, "the viewport shows the new tonemapper's magenta: {samples:?}");
    quit_cleanly(d, child);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A scene with a textured cube named Box and a sun, written beside its texture in `dir`.
fn write_scene(dir: &Path, box_x: f32) -> PathBuf {
    let scene = dir.join("live.scene.ron");
    let text = format!(
        r#"(
    version: 1,
    environment: (sky_ambient: (0.3, 0.3, 0.3), ground_ambient: (0.1, 0.1, 0.1), background: (0.1, 0.1, 0.1)),
    entities: [
        (id: 0, name: Some("Box"), transform: (translation: ({box_x:.1}, 0.0, 0.0)),
         render: Some((model: Cube, material: Some((base_color_texture: Some("t.png")))))),
        (id: 1, name: Some("Sun"), transform: (rotation: (-0.38, 0.0, 0.0, 0.92)),
         light: Some((kind: Directional, color: (1.0, 1.0, 1.0), intensity: 2.0, casts_shadows: false))),
    ],
)
"#
    );
    std::fs::write(dir.join("live.scene.ron.tmp~"), text).unwrap();
    std::fs::rename(dir.join("live.scene.ron.tmp~"), &scene).unwrap();
    scene
}

fn box_x(r: &Value) -> f64 {
    common::editor::entity(r, "Box")["translation"][0].as_f64().unwrap()
}

#[test]
fn a_scene_changed_on_disk_reloads_when_clean_asks_when_dirty_and_its_texture_reloads_too() {
    let xvfb = Xvfb::start("1280x800x24");
    let dir = temp("live-scene");
    let png = |rgba: [u8; 4]| {
        image::save_buffer(dir.join("t.png"), &rgba.repeat(16), 4, 4, image::ExtendedColorType::Rgba8)
            .unwrap()
    };
    png([200, 30, 30, 255]);
    let scene = write_scene(&dir, 0.0);
    let report = dir.join("report.json");
    let scene_arg = scene.display().to_string();
    let mut child = spawn_in(&xvfb, &dir, &[&scene_arg, "--size", "1280x800", "--select", "Box"]);
    let d = xvfb.display.as_str();
    let r = wait_for(&mut child, &report, 300, "the scene, idle", |r| {
        r["loading"] == false && r["selection"] == "Box" && r["idle"] == true
    });
    let camera = r["camera"].clone();
    let window = focus_window(d);

    // No unsaved edits: the change loads at once, the selection and the camera stay.
    write_scene(&dir, 1.5);
    let r = wait_for(&mut child, &report, 120, "the reload", |r| {
        reloads(r, "scenes") == 1 && r["loading"] == false
    });
    assert!((box_x(&r) - 1.5).abs() < 1e-4, "the file's new position");
    assert_eq!(r["selection"], "Box");
    assert_eq!(r["camera"], camera, "the editor camera is the user's");
    assert_eq!(r["dirty"], false);

    // The texture: a new colour reloads; a broken file keeps the old one and names the file.
    png([30, 200, 30, 255]);
    wait_for(&mut child, &report, 120, "the texture reload", |r| reloads(r, "assets") == 1);
    std::fs::write(dir.join("t.png"), b"\x89PNG\r\n\x1a\n truncated").unwrap();
    let r = wait_for(&mut child, &report, 120, "the failed texture", |r| reloads(r, "asset_failures") == 1);
    assert!(console_errors(&r).contains("t.png"), "{}", console_errors(&r));

    // An unsaved edit (Ctrl+D duplicates Box), then a change on disk: a prompt, and Keep mine.
    xdotool(d, &["mousemove", "--window", &window, "640", "400"]);
    xdotool(d, &["key", "ctrl+d"]);
    wait_for(&mut child, &report, 60, "the duplicate", |r| r["dirty"] == true);
    write_scene(&dir, -1.5);
    let r = wait_for(&mut child, &report, 120, "the prompt", |r| {
        r["modal"] == "reload_scene" && r["widgets"]["reload.keep_edits"].is_array()
    });
    let _ = r;
    click_widget(d, &window, &mut child, &report, "reload.keep_edits");
    let r = wait_for(&mut child, &report, 60, "the prompt to close", |r| r["modal"].is_null());
    assert_eq!(r["dirty"], true, "the edits are kept");
    assert!((box_x(&r) - 1.5).abs() < 1e-4, "and the file's change is not applied");
    assert_eq!(reloads(&r, "scenes"), 1);

    // The editor's own save is not a change to reload.
    xdotool(d, &["key", "ctrl+s"]);
    let r = wait_for(&mut child, &report, 120, "our save to be seen and ignored", |r| {
        r["dirty"] == false && reloads(r, "ignored") >= 1
    });
    assert_eq!(reloads(&r, "scenes"), 1);
    assert!(r["modal"].is_null());

    // Dirty again, a change on disk, and Reload and lose edits.
    xdotool(d, &["key", "ctrl+d"]);
    wait_for(&mut child, &report, 60, "the second duplicate", |r| r["dirty"] == true);
    write_scene(&dir, 3.0);
    let r = wait_for(&mut child, &report, 120, "the prompt", |r| {
        r["modal"] == "reload_scene" && r["widgets"]["reload.discard_edits"].is_array()
    });
    let _ = r;
    click_widget(d, &window, &mut child, &report, "reload.discard_edits");
    let r = wait_for(&mut child, &report, 120, "the reload", |r| {
        reloads(r, "scenes") == 2 && r["loading"] == false
    });
    assert!((box_x(&r) - 3.0).abs() < 1e-4);
    assert_eq!(r["dirty"], false);
    assert_eq!(r["entities"].as_array().map(|e| e.len()), Some(2), "the duplicates are gone with the edits");

    // Truncated mid-write: an error naming the file, and the scene stays.
    let text = std::fs::read_to_string(&scene).unwrap();
    std::fs::write(&scene, &text[..text.len() / 2]).unwrap();
    let r = wait_for(&mut child, &report, 120, "the failed reload", |r| reloads(r, "asset_failures") == 2);
    assert!(console_errors(&r).contains("live.scene.ron"), "{}", console_errors(&r));
    assert!((box_x(&r) - 3.0).abs() < 1e-4);
    quit_cleanly(d, child);
    let _ = std::fs::remove_dir_all(&dir);
}
