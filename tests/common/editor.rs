//! Driving `coal edit` in a real window under Xvfb: spawn it with a `--report` file, poll the
//! report, send X input with xdotool.

use super::Xvfb;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// A fresh temporary folder for one test.
pub fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("coal-editor-window-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `coal edit --validate` on `xvfb` with its config (and data) in `dir/config`, its report in
/// `dir/report.json`, and `args` after those.
pub fn spawn_editor(xvfb: &Xvfb, dir: &Path, args: &[&str], env: &[(&str, &str)]) -> Child {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_coal"));
    cmd.args(["edit", "--validate", "--config-dir"])
        .arg(dir.join("config"))
        .arg("--report")
        .arg(dir.join("report.json"))
        .args(args)
        .env("DISPLAY", &xvfb.display)
        .env_remove("WAYLAND_DISPLAY")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    for (k, v) in env {
        cmd.env(k, v);
    }
    cmd.spawn().expect("run coal edit")
}

/// The editor's last report, if it wrote one.
pub fn read_report(path: &Path) -> Option<Value> {
    serde_json::from_str(&std::fs::read_to_string(path).ok()?).ok()
}

/// Polls the editor's report until `done` holds; panics with the last report after `secs`.
pub fn wait_for(
    child: &mut Child,
    path: &Path,
    secs: u64,
    what: &str,
    done: impl Fn(&Value) -> bool,
) -> Value {
    let start = Instant::now();
    let mut last = None;
    while start.elapsed() < Duration::from_secs(secs) {
        if let Ok(Some(status)) = child.try_wait() {
            let out = child.stderr.take().map(|mut e| {
                let mut s = String::new();
                let _ = std::io::Read::read_to_string(&mut e, &mut s);
                s
            });
            panic!(
                "the editor exited ({status}) while waiting for {what}; last report {last:?}; stderr {out:?}"
            );
        }
        if let Some(r) = read_report(path) {
            if done(&r) {
                return r;
            }
            last = Some(r);
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    panic!("timed out waiting for {what}; last report {last:?}");
}

/// Frames the report counts.
pub fn frames(r: &Value) -> u64 {
    r["frames"].as_u64().unwrap_or(0)
}

/// Waits until the editor has drawn `n` more frames (so input sent so far was handled).
pub fn settle(child: &mut Child, path: &Path, n: u64) -> Value {
    let now = read_report(path).map_or(0, |r| frames(&r));
    wait_for(child, path, 120, "frames", |r| frames(r) >= now + n)
}

/// Runs xdotool on `display`; panics naming the arguments when it fails.
pub fn xdotool(display: &str, args: &[&str]) -> String {
    let out = Command::new("xdotool")
        .args(args)
        .env("DISPLAY", display)
        .output()
        .expect("xdotool must be installed for this test (apt-get install xdotool; ci/test.sh does it)");
    assert!(out.status.success(), "xdotool {args:?}: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).trim().to_string()
}

/// The editor's window, given the keyboard focus (no window manager runs under Xvfb).
pub fn focus_window(display: &str) -> String {
    let window = xdotool(display, &["search", "--name", "Coal$"]);
    let window = window.lines().next().expect("the editor's window").to_string();
    xdotool(display, &["windowfocus", "--sync", &window]);
    window
}

/// The entity called `name` in a report.
pub fn entity<'a>(r: &'a Value, name: &str) -> &'a Value {
    r["entities"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["name"] == name)
        .unwrap_or_else(|| panic!("no {name} in {r}"))
}

/// A `[x, y]` of a report.
pub fn point(v: &Value) -> (f64, f64) {
    (v[0].as_f64().unwrap(), v[1].as_f64().unwrap())
}

/// Moves the pointer to `(x, y)` of `window` and clicks the left button.
pub fn click_at(display: &str, window: &str, (x, y): (f64, f64)) {
    let (x, y) = (format!("{}", x.round()), format!("{}", y.round()));
    xdotool(display, &["mousemove", "--window", window, &x, &y]);
    xdotool(display, &["click", "1"]);
}

/// Waits for the editor to exit; panics after `secs`. Returns its status and output.
pub fn wait_exit(mut child: Child, secs: u64, what: &str) -> Output {
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        assert!(start.elapsed() < Duration::from_secs(secs), "the editor did not exit: {what}");
        std::thread::sleep(Duration::from_millis(50));
    }
    child.wait_with_output().unwrap()
}

/// `coal edit` at 1280x800 with the demo's Warm lamp selected, once its intensity field is on
/// screen: the editor, its report's path, and that report.
pub fn spawn_with_the_lamp_selected(xvfb: &Xvfb, dir: &Path) -> (Child, PathBuf, Value) {
    spawn_with_the_lamp_selected_at(xvfb, dir, "1280x800")
}

/// [`spawn_with_the_lamp_selected`] with a window of `size` (WIDTHxHEIGHT).
pub fn spawn_with_the_lamp_selected_at(xvfb: &Xvfb, dir: &Path, size: &str) -> (Child, PathBuf, Value) {
    let report = dir.join("report.json");
    let mut child = spawn_editor(xvfb, dir, &["--size", size, "--select", "Warm lamp"], &[]);
    let r = wait_for(&mut child, &report, 300, "the lamp's intensity field", |r| {
        r["selection"] == "Warm lamp" && r["widgets"]["light.intensity"].is_array()
    });
    (child, report, r)
}

/// Ctrl+Q to the editor (no unsaved changes, so no prompt) and a clean exit: status 0 and
/// no validation message.
pub fn quit_cleanly(display: &str, child: Child) {
    xdotool(display, &["key", "ctrl+q"]);
    super::run::assert_clean_run(&wait_exit(child, 60, "Ctrl+Q"));
}
