//! Nothing a user makes is lost: the editor in a real window under Xvfb, driven with xdotool,
//! survives the edits that crashed it, keeps scene files as they were written, never writes a
//! shipped file, saves the scene to the recovery file when it panics, and leaves every file
//! whole when it is killed mid-save.

mod common;

use common::editor::{
    click_at, entity, focus_window, point, read_report, settle, spawn_editor, spawn_with_the_lamp_selected,
    temp, wait_exit, wait_for, xdotool,
};
use common::run::assert_clean_run;
use common::Xvfb;
use std::path::{Path, PathBuf};
use std::time::Duration;

fn assets() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("assets")
}

/// The demo scene copied into `dir` as a user's own file, with links to its asset folders.
fn users_copy_of_the_demo(dir: &Path) -> (PathBuf, String) {
    let text = std::fs::read_to_string(assets().join("demo.scene.ron")).unwrap();
    for sub in ["spot", "scripts"] {
        std::os::unix::fs::symlink(assets().join(sub), dir.join(sub)).unwrap();
    }
    let path = dir.join("mine.scene.ron");
    std::fs::write(&path, &text).unwrap();
    (path, text)
}

/// Lines of `b` not matched to `a` by a longest common subsequence, and lines of `a` dropped.
fn line_diff(a: &str, b: &str) -> (Vec<String>, usize) {
    let (a, b): (Vec<&str>, Vec<&str>) = (a.lines().collect(), b.lines().collect());
    let mut lcs = vec![vec![0u32; b.len() + 1]; a.len() + 1];
    for i in (0..a.len()).rev() {
        for j in (0..b.len()).rev() {
            lcs[i][j] = if a[i] == b[j] { lcs[i + 1][j + 1] + 1 } else { lcs[i + 1][j].max(lcs[i][j + 1]) };
        }
    }
    let (mut i, mut j, mut added, mut removed) = (0, 0, Vec::new(), 0);
    while i < a.len() || j < b.len() {
        if i < a.len() && j < b.len() && a[i] == b[j] {
            (i, j) = (i + 1, j + 1);
        } else if j < b.len() && (i == a.len() || lcs[i][j + 1] >= lcs[i + 1][j]) {
            added.push(b[j].to_string());
            j += 1;
        } else {
            removed += 1;
            i += 1;
        }
    }
    (added, removed)
}

fn assert_clean_exit(out: &std::process::Output) {
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_clean_run(out);
    assert!(stdout.contains(", 0 validation errors, 0 warnings"), "stdout: {stdout}\nstderr: {stderr}");
}

#[test]
fn typing_a_light_intensity_and_enter_keeps_the_editor_running() {
    let xvfb = Xvfb::start("1280x800x24");
    let dir = temp("intensity");
    let (mut child, report, r) = spawn_with_the_lamp_selected(&xvfb, &dir);
    let d = xvfb.display.as_str();
    let window = focus_window(d);
    // A click on a number field starts typing into it.
    click_at(d, &window, point(&r["widgets"]["light.intensity"]));
    settle(&mut child, &report, 2);
    xdotool(d, &["key", "ctrl+a"]);
    xdotool(d, &["type", "15"]);
    xdotool(d, &["key", "Return"]);
    let r = wait_for(&mut child, &report, 60, "the new intensity", |r| {
        entity(r, "Warm lamp")["intensity"] == 15.0
    });
    assert_eq!(r["undo"], 1, "{r}");
    // The shadow-map previews follow the change (refreshed at most twice a second).
    let captures = r["shadow_captures"].as_u64().unwrap();
    wait_for(&mut child, &report, 60, "the shadow maps of the edit", |r| {
        r["shadow_captures"].as_u64().unwrap() > captures
    });
    xdotool(d, &["key", "ctrl+z"]);
    wait_for(&mut child, &report, 60, "undo", |r| r["undo"] == 0 && r["dirty"] == false);
    xdotool(d, &["key", "ctrl+q"]);
    assert_clean_exit(&wait_exit(child, 60, "Ctrl+Q"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn duplicate_then_save_changes_only_the_new_entitys_lines_and_the_version() {
    let xvfb = Xvfb::start("1280x800x24");
    let dir = temp("duplicate-save");
    let (scene, before) = users_copy_of_the_demo(&dir);
    let report = dir.join("report.json");
    let scene_arg = scene.display().to_string();
    let mut child = spawn_editor(&xvfb, &dir, &[&scene_arg, "--select", "Crate"], &[]);
    let d = xvfb.display.as_str();
    wait_for(&mut child, &report, 300, "the scene", |r| r["selection"] == "Crate" && r["loading"] == false);
    let window = focus_window(d);
    xdotool(d, &["mousemove", "--window", &window, "600", "300"]);
    xdotool(d, &["key", "ctrl+d"]);
    wait_for(&mut child, &report, 60, "the duplicate", |r| r["dirty"] == true);
    xdotool(d, &["key", "ctrl+s"]);
    wait_for(&mut child, &report, 60, "the save", |r| r["dirty"] == false);
    let after = std::fs::read_to_string(&scene).unwrap();
    let (added, removed) = line_diff(&before, &after);
    assert_eq!(removed, 1, "only the version line is replaced: {added:#?}");
    assert!(added.iter().any(|l| l.trim() == "version: 2,"), "{added:#?}");
    assert!(added.len() <= 8, "the new entity's lines and the version: {added:#?}");
    assert!(added.iter().any(|l| l.contains("name: Some(\"Crate")), "{added:#?}");
    assert_eq!(
        std::fs::read_to_string(dir.join("mine.scene.ron.bak")).unwrap(),
        before,
        "the old file is kept"
    );
    // Saving again without a change leaves the file as it is.
    xdotool(d, &["key", "ctrl+s"]);
    settle(&mut child, &report, 3);
    assert_eq!(std::fs::read_to_string(&scene).unwrap(), after);
    xdotool(d, &["key", "ctrl+q"]);
    assert_clean_exit(&wait_exit(child, 60, "Ctrl+Q"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_shipped_demo_opens_as_a_template_and_ctrl_s_asks_for_a_new_path() {
    let xvfb = Xvfb::start("1280x800x24");
    let dir = temp("template");
    let demo = assets().join("demo.scene.ron");
    let before = std::fs::read(&demo).unwrap();
    let report = dir.join("report.json");
    let mut child = spawn_editor(&xvfb, &dir, &["--select", "Crate"], &[]);
    let d = xvfb.display.as_str();
    let r = wait_for(&mut child, &report, 300, "the demo", |r| {
        r["selection"] == "Crate" && r["loading"] == false
    });
    assert!(r["title"].as_str().unwrap().contains("template"), "{r}");
    let window = focus_window(d);
    xdotool(d, &["mousemove", "--window", &window, "600", "300"]);
    xdotool(d, &["key", "ctrl+d"]);
    wait_for(&mut child, &report, 60, "the duplicate", |r| r["dirty"] == true);
    xdotool(d, &["key", "ctrl+s"]);
    wait_for(&mut child, &report, 60, "the Save As prompt", |r| r["modal"] == "save_as");
    assert_eq!(std::fs::read(&demo).unwrap(), before, "the shipped file is untouched");
    xdotool(d, &["key", "Escape"]);
    child.kill().unwrap();
    let _ = child.wait();
    assert_eq!(std::fs::read(&demo).unwrap(), before);
    assert!(!assets().join("recovery.scene.ron").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_failed_vulkan_call_is_a_console_error_and_the_editor_goes_on() {
    let xvfb = Xvfb::start("1280x800x24");
    let dir = temp("failed-call");
    let child =
        spawn_editor(&xvfb, &dir, &["--frames", "8", "--size", "800x500"], &[("COAL_TEST_FAIL_FRAME", "3")]);
    let out = wait_exit(child, 300, "--frames 8");
    assert_clean_exit(&out);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("Frame failed: vkTestInjectedFailure"),
        "the console line is printed on exit: {stderr}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_panic_saves_the_open_scene_to_the_recovery_file_and_the_next_start_offers_it() {
    let xvfb = Xvfb::start("1280x800x24");
    let dir = temp("panic");
    let (scene, _) = users_copy_of_the_demo(&dir);
    let report = dir.join("report.json");
    let trigger = dir.join("panic-now");
    let hook = format!("file:{}", trigger.display());
    let scene_arg = scene.display().to_string();
    let mut child =
        spawn_editor(&xvfb, &dir, &[&scene_arg, "--select", "Crate"], &[("COAL_TEST_PANIC", &hook)]);
    let d = xvfb.display.as_str();
    wait_for(&mut child, &report, 300, "the scene", |r| r["selection"] == "Crate" && r["loading"] == false);
    let window = focus_window(d);
    xdotool(d, &["mousemove", "--window", &window, "600", "300"]);
    xdotool(d, &["key", "ctrl+d"]);
    wait_for(&mut child, &report, 60, "the duplicate", |r| r["dirty"] == true);
    std::fs::write(&trigger, "").unwrap();
    let out = wait_exit(child, 60, "the injected panic");
    let stderr = String::from_utf8_lossy(&out.stderr);
    // Status 2 with the panic named, and the device still torn down cleanly (no leak reported).
    common::run::assert_exit(&out, 2, true);
    assert!(stderr.contains("injected panic") && stderr.contains("recovery"), "{stderr}");
    let recovery = dir.join("config/recovery.scene.ron");
    let text = std::fs::read_to_string(&recovery).expect("the recovery file");
    assert_eq!(text.matches("name: Some(\"Crate").count(), 2, "the unsaved duplicate is in it");
    // The next start offers it.
    std::fs::remove_file(&trigger).unwrap();
    let _ = std::fs::remove_file(&report);
    let mut child = spawn_editor(&xvfb, &dir, &[], &[]);
    wait_for(&mut child, &report, 300, "the recovery prompt", |r| r["modal"] == "recover");
    child.kill().unwrap();
    let _ = child.wait();
    let (doc, _) = coal_editor::files::read_recovery(&recovery).expect("the recovery file loads");
    assert_eq!(doc.path.as_deref(), Some(scene.as_path()), "it knows which file it was a copy of");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn killing_the_editor_while_it_saves_leaves_the_old_or_the_new_file_never_a_partial_one() {
    let xvfb = Xvfb::start("1280x800x24");
    let dir = temp("kill");
    let (scene, _) = users_copy_of_the_demo(&dir);
    let report = dir.join("report.json");
    let recovery = dir.join("config/recovery.scene.ron");
    let scene_arg = scene.display().to_string();
    let mut saves = 0;
    for round in 0..8u64 {
        let _ = std::fs::remove_file(&report);
        let mut child =
            spawn_editor(&xvfb, &dir, &[&scene_arg, "--size", "640x400"], &[("COAL_TEST_SAVE_LOOP", "1")]);
        wait_for(&mut child, &report, 300, "the scene", |r| r["loading"] == false);
        // Each frame saves and autosaves ten times: a kill at any moment is most likely mid-write.
        std::thread::sleep(Duration::from_millis(150 + 97 * round));
        // Child::kill is SIGKILL: no handler, no clean-up, as when the power goes.
        child.kill().unwrap();
        let _ = child.wait();
        let text = std::fs::read_to_string(&scene).expect("the scene file exists");
        let loaded = coal_engine::scene_file::load_scene_file(&scene, &|_| {})
            .unwrap_or_else(|e| panic!("round {round}: the scene file is whole: {e}\n{text}"));
        assert_eq!(loaded.scene.world.len(), 10, "round {round}");
        if recovery.exists() {
            coal_editor::files::read_recovery_copy(&recovery)
                .unwrap_or_else(|e| panic!("round {round}: the recovery file loads: {e}"));
        }
        saves += read_report(&report).map_or(0, |_| 1);
    }
    assert!(saves > 0);
    let _ = std::fs::remove_dir_all(&dir);
}
