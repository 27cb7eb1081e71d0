//! The swapchain path in a real window under Xvfb: presented frames through the resizes and
//! minimises the test asks for, with zero validation messages, and exactly as many swapchain
//! rebuilds and skipped frames as those steps call for.

mod common;

use common::run::{assert_clean_run, coal_command, summary_numbers};
use common::Xvfb;

/// Runs `coal view --frames 60 --exercise SCRIPT` at 256x256 and returns (presented, skipped,
/// rebuilds) from its summary line.
fn view_with(xvfb: &Xvfb, script: &str) -> (u32, u32, u32) {
    let output = coal_command()
        .args(["view", "--frames", "60", "--validate", "--size", "256x256", "--exercise", script])
        .env("DISPLAY", &xvfb.display)
        .output()
        .expect("run coal view");
    assert_clean_run(&output);
    // "presented P frames, skipped S with no window area, R swapchain rebuilds, O out of date or
    // suboptimal, E validation errors, W warnings"
    let numbers = summary_numbers(&output, "presented ");
    let [presented, skipped, rebuilds, _, _, _] = numbers[..] else {
        panic!("unexpected summary: {numbers:?}")
    };
    (presented, skipped, rebuilds)
}

#[test]
fn window_presents_60_frames_through_the_resizes_and_minimises_asked_for() {
    let xvfb = Xvfb::start("1024x768x24");
    // Each size change rebuilds once (a minimised window has nothing to rebuild); each frame
    // between a minimise and the next step is skipped, not presented.
    let cases = [
        // Two resizes, 7 frames minimised, restored at a third size: 3 rebuilds.
        ("6:320x200,12:200x300,18:min,25:288x256", (60, 7, 3)),
        // Minimised for 4 frames, restored at the size it had: 1 rebuild.
        ("10:min,14:256x256", (60, 4, 1)),
        // No change at all: the swapchain is built once and never rebuilt.
        ("1000:320x200", (60, 0, 0)),
    ];
    for (script, expected) in cases {
        assert_eq!(view_with(&xvfb, script), expected, "--exercise {script}");
    }
}
