//! The swapchain path in a real window under Xvfb: 60 presented frames through three resizes
//! and a minimise, with zero validation messages.

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};

/// An Xvfb server on a free display, killed on drop.
struct Xvfb {
    child: Child,
    display: String,
}

impl Xvfb {
    fn start() -> Xvfb {
        // -displayfd makes the server pick a free display and print its number when ready.
        let mut child = Command::new("Xvfb")
            .args(["-displayfd", "1", "-screen", "0", "1024x768x24", "-nolisten", "tcp"])
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("Xvfb must be installed for this test (apt-get install xvfb; ci/test.sh does it)");
        let mut line = String::new();
        BufReader::new(child.stdout.take().unwrap()).read_line(&mut line).expect("Xvfb display number");
        Xvfb { child, display: format!(":{}", line.trim()) }
    }
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

#[test]
fn window_presents_60_frames_through_resizes_and_a_minimise() {
    let xvfb = Xvfb::start();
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
