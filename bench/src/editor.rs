//! `coal bench editor`: the editor's frame time, the share of it its UI takes, and what the
//! editor costs when nothing happens.

use coal_runtime::CliError;
use coal_vk::context::Validation;

/// `coal bench editor`: the editor on `scene` (the demo) at `size`, `frames` frames after
/// [`coal_editor::BENCH_WARM_UP`] warm-up ones, with the first entity that draws selected (so its gizmo and bounds are drawn);
/// prints the mean time of every stage and the UI's share of the frame; then leaves it idle for
/// `idle_secs` and prints the CPU it used meanwhile.
pub fn editor(
    scene: Option<std::path::PathBuf>,
    size: (u32, u32),
    frames: u32,
    idle_secs: f64,
) -> Result<String, CliError> {
    let idle = std::time::Duration::try_from_secs_f64(idle_secs)
        .map_err(|_| CliError::Input(format!("--idle-secs {idle_secs}: not a number of seconds")))?;
    let config = std::env::temp_dir().join(format!("coal-bench-editor-{}", std::process::id()));
    let report = coal_editor::run(&coal_editor::EditOptions {
        scene: Some(scene.unwrap_or_else(coal_runtime::scenes::demo_scene_path)),
        size,
        frames: Some(frames + coal_editor::BENCH_WARM_UP),
        screenshot: None,
        validation: Validation::from_env(),
        settings: coal_editor::editor_settings::<&str>(&[]).unwrap_or_default(),
        vsync: false,
        trace: None,
        report: None,
        config_dir: Some(config.clone()),
        bench: true,
        select: None,
        exercise: Default::default(),
        bench_idle: (!idle.is_zero()).then_some(idle),
        shader_dir: None,
    })
    .map_err(|e| match e {
        coal_editor::EditError::Validation(n) => CliError::Validation(n),
        e => CliError::Input(format!("coal bench editor: {e}")),
    })?;
    let _ = std::fs::remove_dir_all(&config);
    let get = |name: &str| report.timings.iter().find(|(n, _)| n == name).map_or(0.0, |(_, ms)| ms.median);
    let frame = get("frame");
    let ui: f64 = report.timings.iter().filter(|(n, _)| n.starts_with("ui:")).map(|(_, ms)| ms.median).sum();
    let mut out = format!(
        "editor at {}x{}, {} frames after {} warm-up ones, the first drawing entity selected; ms: median (min-max) over the frames\n",
        size.0,
        size.1,
        frames,
        coal_editor::BENCH_WARM_UP
    );
    for (name, ms) in &report.timings {
        out += &format!("  {name:<40} {:>24} ms\n", ms.to_string());
    }
    out += &format!(
        "UI (egui run + tessellation + the UI passes on the GPU), medians: {ui:.2} ms of {frame:.2} ms = {:.1}% (goal < 10%: {})\n",
        100.0 * ui / frame.max(1e-9),
        if ui < 0.1 * frame { "met" } else { "NOT met" }
    );
    if let Some(idle) = report.idle {
        out += &format!(
            "idle: {:.1}% of one core over {:.1} s (all threads; from when the last timed frame's tail was drawn), {} frames drawn (goal < 5%: {})\n",
            idle.cpu_percent,
            idle.seconds,
            idle.frames,
            if idle.cpu_percent < 5.0 { "met" } else { "NOT met" }
        );
    }
    Ok(out)
}
