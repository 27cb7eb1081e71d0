//! Helpers shared by the integration tests: validated rendering and image comparison.
#![allow(dead_code)]

pub mod editor;
pub mod graphs;
pub mod run;

use coal::headless::{render_scene, RenderOptions, RenderOutput};
use coal::scenes::LoadedScene;
use coal_vk::context::MessageLog;
use coal_vk::{vk, Validation};

/// Renders `scene` at `size` into `format` with the validation layer required, and asserts
/// the layer reported nothing (errors, hazards, warnings or leaks).
pub fn render_validated(scene: &mut LoadedScene, size: (u32, u32), format: vk::Format) -> RenderOutput {
    render_validated_with(scene, size, format, &[])
}

/// [`render_validated`] with `--set` style settings.
pub fn render_validated_with(
    scene: &mut LoadedScene,
    size: (u32, u32),
    format: vk::Format,
    set: &[&str],
) -> RenderOutput {
    let settings = coal_engine::settings::RenderSettings::from_assignments(set).expect("settings");
    let output = render_scene(
        scene,
        &RenderOptions {
            size,
            format,
            validation: Validation::Required,
            settings,
            ..RenderOptions::default()
        },
    )
    .expect("render failed");
    assert!(output.validated, "the validation layer must be on in tests");
    assert_clean(&output.messages);
    output
}

/// A device with the validation layer required, its message log, and the built-in shaders
/// without a disk cache: what the compute-shader tests run on. Drop the device before checking
/// the log, so leaks are reported too.
pub fn validated_compute_device(
) -> (std::sync::Arc<coal_vk::Device>, std::sync::Arc<MessageLog>, coal_vk::ShaderLibrary) {
    let device = coal_vk::create_device(
        &coal_vk::InstanceDesc { validation: Validation::Required, surface_extensions: Vec::new() },
        &coal_vk::DeviceDesc::default(),
    )
    .expect("device");
    let log = device.instance.messages();
    (device, log, coal_vk::ShaderLibrary::builtin().with_cache_dir(None))
}

/// Turns on, for devices made from now on, the layer's synchronization checks across queue
/// submissions (off by default in the layer: they compare command buffers of different
/// submissions) and the slow-GPU hook, so that a frame counts as finished only once waited
/// for. It sets the environment: only for a test binary with this one test.
pub fn check_sync_across_submissions() {
    std::env::set_var("COAL_TEST_SLOW_GPU", "1");
    std::env::set_var(
        "VK_LAYER_ENABLES",
        "VK_VALIDATION_FEATURE_ENABLE_SYNCHRONIZATION_VALIDATION_EXT:VALIDATION_CHECK_ENABLE_SYNCHRONIZATION_VALIDATION_QUEUE_SUBMIT",
    );
}

/// Fails with every message if the layer reported any warning or error.
pub fn assert_clean(log: &MessageLog) {
    let messages = log.messages();
    assert!(
        messages.is_empty(),
        "validation reported {} message(s):\n{}",
        messages.len(),
        messages
            .iter()
            .map(|m| format!("[{:?}] {}: {}", m.severity, m.id, m.text))
            .collect::<Vec<_>>()
            .join("\n")
    );
}

/// Peak signal-to-noise ratio of two RGBA8 images over RGB, in dB (infinite when equal).
pub fn psnr(a: &[u8], b: &[u8]) -> f64 {
    assert_eq!(a.len(), b.len());
    let (mut sum, mut n) = (0f64, 0usize);
    for (pa, pb) in a.chunks_exact(4).zip(b.chunks_exact(4)) {
        for c in 0..3 {
            let d = pa[c] as f64 - pb[c] as f64;
            sum += d * d;
            n += 1;
        }
    }
    let mse = sum / n as f64;
    if mse == 0.0 {
        f64::INFINITY
    } else {
        10.0 * (255.0f64 * 255.0 / mse).log10()
    }
}

/// Golden-image thresholds, shared by every golden test: lavapipe is deterministic for a given
/// Mesa build, so a correct render matches almost exactly; the margin absorbs rounding that
/// differs between CPUs (LLVM picks different vector code per host), not visible changes.
pub const GOLDEN_MAX_FLIP_MEAN: f64 = 0.002;
/// At most this fraction of pixels may differ by more than [`GOLDEN_CHANNEL_TOLERANCE`].
pub const GOLDEN_MAX_DIFFERING: f64 = 0.001;
/// The per-channel difference a pixel may have and still count as matching.
pub const GOLDEN_CHANNEL_TOLERANCE: u8 = 8;

/// (FLIP mean, fraction of pixels off by more than the tolerance) of `test` against `golden`.
pub fn golden_score(golden: &image::RgbaImage, test: &image::RgbaImage) -> (f64, f64) {
    (
        coal_bench::quality::metrics::flip_mean(golden, test),
        fraction_differing(golden.as_raw(), test.as_raw(), GOLDEN_CHANNEL_TOLERANCE),
    )
}

/// Whether a [`golden_score`] is within both limits.
pub fn golden_passes((flip, differing): (f64, f64)) -> bool {
    flip <= GOLDEN_MAX_FLIP_MEAN && differing <= GOLDEN_MAX_DIFFERING
}

/// Fraction of pixels where some RGB channel differs by more than `tolerance`.
pub fn fraction_differing(a: &[u8], b: &[u8], tolerance: u8) -> f64 {
    let total = a.len() / 4;
    let differing = a
        .chunks_exact(4)
        .zip(b.chunks_exact(4))
        .filter(|(pa, pb)| (0..3).any(|c| pa[c].abs_diff(pb[c]) > tolerance))
        .count();
    differing as f64 / total as f64
}

/// Narkowicz's ACES fit, as tonemap.frag applies it (exposure 1).
pub fn aces(x: f32) -> f32 {
    ((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14)).clamp(0.0, 1.0)
}

/// An Xvfb server on a free display, killed on drop.
pub struct Xvfb {
    child: std::process::Child,
    /// Its display, for `DISPLAY`.
    pub display: String,
}

impl Xvfb {
    /// Starts a server with one screen of `screen` (WIDTHxHEIGHTxDEPTH).
    pub fn start(screen: &str) -> Xvfb {
        use std::io::BufRead;
        // -displayfd makes the server pick a free display and print its number when ready.
        let mut child = std::process::Command::new("Xvfb")
            .args(["-displayfd", "1", "-screen", "0", screen, "-nolisten", "tcp"])
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::null())
            .spawn()
            .expect("Xvfb must be installed for this test (apt-get install xvfb; ci/test.sh does it)");
        let mut line = String::new();
        std::io::BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut line)
            .expect("Xvfb display number");
        Xvfb { child, display: format!(":{}", line.trim()) }
    }
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}
