//! The swapchain path in a real window under Xvfb: 60 presented frames through three resizes
//! and a minimise, with zero validation messages.

mod common;

use common::Xvfb;
use std::process::Command;

#[test]
fn window_presents_60_frames_through_resizes_and_a_minimise() {
    let xvfb = Xvfb::start("1024x768x24");
    let output = Command::new(env!("CARGO_BIN_EXE_coal"))
        .args(["view", "--frames", "60", "--exercise", "--validate", "--size", "256x256"])
        .env("DISPLAY", &xvfb.display)
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .expect("run coal view");
    let stdout = String::from_utf8_lossy(&output.stdout);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(0), "stdout: {stdout}\nstderr: {stderr}");
    let numbers: Vec<u32> = stdout
        .split(|c: char| !c.is_ascii_digit())
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().unwrap())
        .collect();
    // "presented P frames, skipped S with no window area, R swapchain rebuilds, E validation errors, W warnings"
    let [presented, skipped, rebuilds, errors, warnings] = numbers[..] else {
        panic!("unexpected summary: {stdout}");
    };
    assert_eq!(presented, 60);
    assert!(skipped > 0, "the minimised window must skip frames: {stdout}");
    assert!(rebuilds >= 4, "three resizes and a restore must rebuild the swapchain: {stdout}");
    assert_eq!((errors, warnings), (0, 0), "{stdout}\n{stderr}");
}
