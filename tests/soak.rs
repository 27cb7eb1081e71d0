//! Soak at small size (the full run is `coal bench soak`, figures in the README): the demo scene
//! with scripts that move, spawn and despawn entities, its assets uploaded again every 100
//! frames, rendered for hundreds of frames under validation. The device's live allocations,
//! memory blocks, descriptor sets, images, buffers and deferred destructions after the last
//! frame equal those after warm-up; and a leak of one buffer a frame is caught.
//!
//! Resident memory is printed, not asserted: in a debug build under the validation layer it
//! moves by megabytes as the layer's and the driver's caches fill, and the release benchmark
//! over 5,000 frames is where it is judged.

mod common;

use coal_bench::soak::{run_headless, SoakOptions, SoakReport};
use coal_vk::context::Validation;

fn small_soak(frames: u32, leak_per_frame: bool) -> SoakReport {
    let report = run_headless(&SoakOptions {
        frames,
        size: (32, 32),
        warm_up: 60,
        every: 100,
        reupload_every: 100,
        editor: false,
        validation: Validation::Required,
        leak_per_frame,
    })
    .expect("soak");
    println!("{report}");
    assert_eq!(report.validation, Some(0), "validation errors:\n{report}");
    report
}

#[test]
fn device_objects_after_300_frames_equal_those_after_warm_up() {
    let report = small_soak(300, false);
    let (warm, end) = (report.warm(), report.end());
    assert_eq!((warm.frame, end.frame), (60, 300));
    // Sanity: the counters see the renderer's objects at all (a counter stuck at 0 would pass).
    assert!(warm.counts.allocations > 0 && warm.counts.descriptor_sets > 0, "{report}");
    assert!(warm.counts.images > 0 && warm.counts.buffers > 0 && warm.counts.memory_blocks > 0, "{report}");
    assert_eq!(warm.counts, end.counts, "device objects grew:\n{report}");
    for sample in &report.samples {
        assert_eq!(sample.counts, warm.counts, "frame {}:\n{report}", sample.frame);
    }
}

#[test]
fn soak_catches_one_buffer_leaked_per_frame() {
    let report = small_soak(120, true);
    let growing: Vec<_> = report.growing().into_iter().map(|v| v.name).collect();
    for counter in ["allocations", "allocated_bytes", "buffers"] {
        assert!(growing.contains(&counter), "{counter} should grow by a buffer a frame:\n{report}");
    }
    assert_eq!(report.end().counts.buffers - report.warm().counts.buffers, 120 - 60, "{report}");
}

/// The editor's window under Xvfb, through `coal bench soak --editor`: the shadow-map and
/// render-graph panels on screen, the counters read from its per-frame report.
#[test]
fn editor_device_objects_stay_flat_with_its_panels_open() {
    let xvfb = common::Xvfb::start("1280x800x24");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_coal"))
        .args([
            "bench",
            "soak",
            "--editor",
            "--validate",
            "--frames",
            "160",
            "--warm-up",
            "60",
            "--size",
            "640x400",
        ])
        .env("DISPLAY", &xvfb.display)
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .expect("run coal bench soak --editor");
    let stdout = String::from_utf8_lossy(&out.stdout);
    common::run::assert_clean_run(&out);
    // Verdict lines: "  NAME  WARM -> END  FLAT|GROWING".
    let verdicts: Vec<&str> = stdout.lines().filter(|l| l.contains(" -> ")).collect();
    assert!(verdicts.len() >= 8, "no verdicts in:\n{stdout}");
    for line in verdicts.iter().filter(|l| !l.trim_start().starts_with("resident_bytes")) {
        assert!(line.trim_end().ends_with("FLAT"), "{line}\n{stdout}");
    }
    assert!(stdout.contains("validation: 0 failing messages"), "{stdout}");
}
