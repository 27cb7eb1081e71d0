//! Swapchain lifetimes in real windows under Xvfb, with the validation layer on: 100 resizes in
//! a row, minimise and restore, and resizes between an acquire and its present that the
//! swapchain hears of only from the surface (lavapipe reports the next acquire suboptimal), in
//! `coal view` and in `coal edit`. A rebuild that destroyed what a submission or a present
//! still used, or leaked a retired swapchain, would be a validation error, and every run must
//! exit 0 with zero errors and warnings.
//!
//! The programs run with the `COAL_TEST_SLOW_GPU` hook: a submission counts as finished only
//! once the program has waited for it, so the layer sees the previous frame in flight when a
//! rebuild or a drop happens, as on a GPU behind the CPU. Without it lavapipe has finished each
//! small frame before the next begins, and destroying the old swapchain at once (or retiring
//! the editor's viewport one submission too early) passes unnoticed; with it, either fails.

mod common;

use common::editor::temp;
use common::run::{assert_clean_run, coal_command, summary_numbers};
use common::Xvfb;
use std::process::Output;

/// Sizes from 64x64 to 200x150 (small, so that 100 frames stay quick), each different from
/// the one before it.
const SIZES: [(u32, u32); 7] = [(64, 64), (96, 72), (128, 96), (160, 120), (200, 150), (120, 90), (80, 60)];

/// A resize at each of frames 1..=100.
fn hundred_resizes() -> String {
    (1..=100)
        .map(|i| {
            let (w, h) = SIZES[i % SIZES.len()];
            format!("{i}:{w}x{h}")
        })
        .collect::<Vec<_>>()
        .join(",")
}

/// Resizes behind the swapchain's back (three), minimises (two) and restores, plain resizes:
/// seven frames skipped, six rebuilds (each late resize, each plain one, each restore).
const MINIMISE_AND_LATE: &str =
    "4:late:160x120,8:96x96,12:late:200x150,16:min,20:100x80,24:late:64x64,28:min,31:64x64";
const LATE_RESIZES: u32 = 3;

/// Runs `coal COMMAND` (view or edit) at 100x100 for `frames` frames through `script`, with
/// the slow-GPU hook, and asserts it exited 0 with no validation message.
fn run(xvfb: &Xvfb, command: &str, frames: u32, script: &str) -> Output {
    let dir = temp(&format!("lifetimes-{command}-{frames}"));
    let mut coal = coal_command();
    coal.args([command, "--validate", "--size", "100x100", "--frames", &frames.to_string()])
        .args(["--exercise", script])
        .env("COAL_TEST_SLOW_GPU", "1")
        .env("DISPLAY", &xvfb.display);
    if command == "edit" {
        coal.arg("--config-dir").arg(dir.join("config"));
    }
    let output = coal.output().expect("run coal");
    assert_clean_run(&output);
    let _ = std::fs::remove_dir_all(&dir);
    output
}

/// (presented, skipped, rebuilds, surface reports) of `coal view`'s summary.
fn view_figures(output: &Output) -> (u32, u32, u32, u32) {
    let numbers = summary_numbers(output, "presented ");
    let [presented, skipped, rebuilds, reports, 0, 0] = numbers[..] else { panic!("{numbers:?}") };
    (presented, skipped, rebuilds, reports)
}

/// (rebuilds, surface reports, skipped) of `coal edit --exercise`'s swapchain line.
fn edit_figures(output: &Output) -> (u32, u32, u32) {
    let numbers = summary_numbers(output, "swapchain: ");
    let [rebuilds, reports, skipped] = numbers[..] else { panic!("{numbers:?}") };
    (rebuilds, reports, skipped)
}

#[test]
fn viewer_rebuilds_its_swapchain_100_times_in_a_row_without_validation_messages() {
    let xvfb = Xvfb::start("1024x768x24");
    let (presented, skipped, rebuilds, _) = view_figures(&run(&xvfb, "view", 110, &hundred_resizes()));
    assert_eq!((presented, skipped, rebuilds), (110, 0, 100));
}

#[test]
fn viewer_survives_minimise_restore_and_resizes_the_surface_reports() {
    let xvfb = Xvfb::start("1024x768x24");
    let (presented, skipped, rebuilds, reports) = view_figures(&run(&xvfb, "view", 40, MINIMISE_AND_LATE));
    assert_eq!((presented, skipped, rebuilds), (40, 7, 6));
    assert!(reports >= LATE_RESIZES, "each late resize is reported by the surface: {reports}");
}

#[test]
fn editor_rebuilds_its_swapchain_100_times_in_a_row_without_validation_messages() {
    let xvfb = Xvfb::start("1024x768x24");
    let output = run(&xvfb, "edit", 105, &hundred_resizes());
    let (rebuilds, _, skipped) = edit_figures(&output);
    assert_eq!((rebuilds, skipped), (100, 0));
}

#[test]
fn editor_survives_minimise_restore_and_resizes_the_surface_reports() {
    let xvfb = Xvfb::start("1024x768x24");
    let output = run(&xvfb, "edit", 40, MINIMISE_AND_LATE);
    let (rebuilds, reports, skipped) = edit_figures(&output);
    assert_eq!((rebuilds, skipped), (6, 7));
    assert!(reports >= LATE_RESIZES, "each late resize is reported by the surface: {reports}");
}
