//! `coal bench frame`: what a frame costs. Median wall time per frame in the pipelined loop of
//! `coal render` (two frames in flight), CPU time per stage and GPU time per pass, for forward
//! against deferred at 1, 16, 64, 256 and 1,024 lights (with the light-culling pass's own time
//! and the many-lights goals), and for the scene's own passes against the same scene with every
//! pass culling would drop forced on. Prints what it measured; asserts nothing.

pub mod lights;

use crate::session::{self, Session};
use crate::trace::{self, fmt_ms, RunStats};
use coal_engine::settings::RenderSettings;
use coal_runtime::headless::load_scene;
use coal_runtime::scenes::LoadedScene;
use coal_runtime::CliError;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

/// What `coal bench frame` was asked to do.
#[derive(Clone, Debug)]
pub struct FrameOptions {
    /// The scene file; the demo scene when `None`.
    pub scene: Option<PathBuf>,
    /// Timed frames per row.
    pub frames: u32,
    /// Frames rendered before timing starts, per row.
    pub warmup: u32,
    /// Output sizes, each giving one block of rows.
    pub sizes: Vec<(u32, u32)>,
    /// Light counts of the forward/deferred rows.
    pub light_counts: Vec<usize>,
    /// Settings (`KEY=VALUE`) every row takes after its own.
    pub set: Vec<String>,
}

impl Default for FrameOptions {
    fn default() -> Self {
        FrameOptions {
            scene: None,
            frames: 100,
            warmup: 2,
            sizes: vec![(1280, 720), (1920, 1080)],
            light_counts: vec![1, 16, 64, 256, 1024],
            set: Vec::new(),
        }
    }
}

/// CPU stages of a frame, from the profiler's span names: the update thread's two, the main
/// thread's plan and submit (spans nested in plan are part of it), recording summed over the
/// worker threads (CPU time, so it can exceed its wall time), and `begin`: the whole
/// `begin_frame`, whose wait for a frame slot is where a GPU-bound loop spends its time.
pub const CPU_STAGES: [&str; 6] = ["update", "extract", "plan", "record", "submit", "begin"];

/// Maps a CPU span name to its column in [`CPU_STAGES`].
pub fn cpu_stage(name: &str) -> Option<&'static str> {
    match name {
        "update" => Some("update"),
        "extract" => Some("extract"),
        "plan" => Some("plan"),
        "submit" => Some("submit"),
        session::BEGIN_FRAME_SPAN => Some("begin"),
        _ if name.starts_with("record ") => Some("record"),
        _ => None,
    }
}

/// Timed frames per round: each row of a comparison renders this many in turn with the other.
/// Longer than the quality benchmark's rounds, since each round repeats the warm-up frames and
/// a 1080p frame with 64 lights takes tens of seconds on lavapipe.
pub const ROUND_FRAMES: u32 = 10;

/// One configuration of a comparison: the path, the row's label, its settings and the lights
/// the scene is given (`None`: its own).
struct Variant {
    path: &'static str,
    label: String,
    set: Vec<String>,
    lights: Option<usize>,
}

/// "1 light", "64 lights".
fn light_label(count: usize) -> String {
    format!("{count} light{}", if count == 1 { "" } else { "s" })
}

/// One measured configuration.
struct Row {
    size: (u32, u32),
    path: &'static str,
    variant: String,
    stats: RunStats,
}

fn loaded(options: &FrameOptions) -> Result<LoadedScene, CliError> {
    let scene = load_scene(None, options.scene.as_deref())?;
    for w in &scene.warnings {
        eprintln!("warning: {w}");
    }
    Ok(scene)
}

fn settings(assignments: &[String]) -> Result<RenderSettings, CliError> {
    RenderSettings::from_assignments(assignments).map_err(|e| CliError::Input(e.to_string()))
}

/// `coal bench frame`: renders every configuration and returns the table.
pub fn frame(options: &FrameOptions) -> Result<String, CliError> {
    let started = Instant::now();
    // A bad --set fails before anything is rendered.
    settings(&options.set)?;
    let mut scene = loaded(options)?;
    let first_size = options.sizes.first().copied().unwrap_or((1280, 720));
    let mut session = Session::new(&scene, first_size)?;
    let device = session.device_name();
    let mut rows: Vec<Row> = Vec::new();
    let total_rows = options.sizes.len() * (options.light_counts.len() * 2 + 2);
    // The rows of a comparison take turns round by round (see `trace::rounds`).
    let mut measure = |session: &mut Session,
                       scene: &mut LoadedScene,
                       size: (u32, u32),
                       variants: Vec<Variant>|
     -> Result<(), CliError> {
        let rounds = trace::rounds(options.frames, ROUND_FRAMES);
        let mut traces: Vec<Vec<(trace::Trace, usize)>> = vec![Vec::new(); variants.len()];
        for (round, &frames) in rounds.iter().enumerate() {
            for (i, v) in variants.iter().enumerate() {
                eprint!(
                    "[{}/{total_rows}, round {}/{}] {}x{} {} {}, {frames} frames: ",
                    rows.len() + i + 1,
                    round + 1,
                    rounds.len(),
                    size.0,
                    size.1,
                    v.path,
                    v.label,
                );
                match v.lights {
                    Some(count) => lights::set_light_count(scene, count),
                    None => lights::restore_lights(scene),
                }
                let t = Instant::now();
                let set: Vec<String> = v.set.iter().chain(&options.set).cloned().collect();
                let trace = session.run(scene, &settings(&set)?, options.warmup, frames, 1.0 / 60.0)?;
                let stats = RunStats::from_trace(&trace, frames as usize, cpu_stage);
                eprintln!(
                    "{} ms a frame, {} GPU ms ({:.1} s)",
                    fmt_ms(stats.frame_ms),
                    fmt_ms(stats.gpu_total_ms),
                    t.elapsed().as_secs_f64()
                );
                traces[i].push((trace, frames as usize));
            }
        }
        for (v, traces) in variants.into_iter().zip(traces) {
            let stats = RunStats::from_rounds(&traces, cpu_stage);
            rows.push(Row { size, path: v.path, variant: v.label, stats });
        }
        lights::restore_lights(scene);
        Ok(())
    };
    for &size in &options.sizes {
        session.resize(size)?;
        // Every light count on both paths takes turns in each round: the ratios between counts
        // come from the same sitting, alternated.
        let lit: Vec<Variant> = (options.light_counts.iter())
            .flat_map(|&count| {
                ["forward", "deferred"].map(|path| Variant {
                    path,
                    label: light_label(count),
                    set: vec![format!("path={path}")],
                    lights: Some(count),
                })
            })
            .collect();
        measure(&mut session, &mut scene, size, lit)?;
        let own = |label: &str, set: Vec<String>| Variant {
            path: "forward",
            label: label.to_owned(),
            set,
            lights: None,
        };
        let pair = vec![own("culled", Vec::new()), own("forced", vec!["force_passes=on".to_owned()])];
        measure(&mut session, &mut scene, size, pair)?;
    }
    session.close()?;
    Ok(report(options, &device, &rows, started.elapsed().as_secs_f64()))
}

fn report(options: &FrameOptions, device: &str, rows: &[Row], seconds: f64) -> String {
    let scene = options.scene.as_ref().map_or("the demo scene".to_owned(), |p| p.display().to_string());
    let mut out = format!(
        "coal bench frame: {scene} on {device}, {} frames per row in rounds of up to {ROUND_FRAMES} (each \
         after {} warm-up frames) alternating with the row it is compared with, {} frames in flight\n",
        options.frames,
        options.warmup,
        coal_vk::renderer::FRAMES_IN_FLIGHT
    );
    if !options.set.is_empty() {
        let _ = writeln!(out, "every row with {}", options.set.join(" "));
    }
    if settings(&options.set).is_ok_and(|s| s.shadow_cache) {
        out += "shadow_cache=on: a shadow face is rendered only when its view or casters change (every \
                frame with force_passes; --set shadow_cache=off renders them every frame, as moving casters do)\n";
    }
    out += "frame ms: median wall time from one frame's start to the next. CPU ms: median per frame of each \
            stage (record: summed over the worker threads; begin: Renderer::begin_frame, the wait for a free \
            frame slot and the read-back of its timestamps). GPU ms: median per pass from timestamp queries \
            (bloom: its chain's passes summed; shadow N: a point light's cube faces summed); total: median of the per-frame sums.\n\n";
    let _ = write!(out, "{:<10} {:<9} {:<10} {:>22}", "resolution", "path", "variant", "frame ms (rounds)");
    for stage in CPU_STAGES {
        let _ = write!(out, " {stage:>8}");
    }
    let _ = writeln!(out, " {:>9}  GPU ms per pass", "GPU total");
    for row in rows {
        let size = format!("{}x{}", row.size.0, row.size.1);
        let _ = write!(
            out,
            "{size:<10} {:<9} {:<10} {:>22}",
            row.path,
            row.variant,
            row.stats.frame_rounds.to_string()
        );
        for stage in CPU_STAGES {
            let ms = row.stats.cpu_ms.get(stage).copied().unwrap_or(0.0);
            let _ = write!(out, " {:>8}", fmt_ms(ms));
        }
        let _ = writeln!(out, " {:>9}  {}", fmt_ms(row.stats.gpu_total_ms), row.stats.compact_passes());
    }
    out += "\n";
    for &size in &options.sizes {
        let at = |path: &str, variant: &str| {
            rows.iter().find(|r| r.size == size && r.path == path && r.variant == variant).map(|r| &r.stats)
        };
        let res = format!("{}x{}", size.0, size.1);
        if let Some(most) = options.light_counts.iter().max() {
            let variant = light_label(*most);
            if let (Some(f), Some(d)) = (at("forward", &variant), at("deferred", &variant)) {
                let _ = writeln!(
                    out,
                    "goal: deferred faster than forward at {most} lights, {res}: forward {} ms, deferred {} ms \
                     a frame (median (min-max) of the rounds' medians): {}",
                    f.frame_rounds,
                    d.frame_rounds,
                    if d.rounds < 2 || f.rounds < 2 {
                        "not judged: one round each has no spread (use --frames 20 or more)".to_owned()
                    } else {
                        verdict(&d.frame_rounds, &f.frame_rounds)
                    }
                );
            }
        }
        for path in ["forward", "deferred"] {
            for (more, fewer, bound) in [(64, 1, 2.0), (1024, 64, 1.25)] {
                let (Some(m), Some(f)) = (at(path, &light_label(more)), at(path, &light_label(fewer))) else {
                    continue;
                };
                let ratio = m.frame_rounds.min / f.frame_rounds.min;
                let _ = writeln!(
                    out,
                    "goal: {path} at {res}, {more} lights within {bound}x of {fewer} (min of the rounds' medians): \
                     {} ms against {} ms, {ratio:.2}x: {}",
                    fmt_ms(m.frame_rounds.min),
                    fmt_ms(f.frame_rounds.min),
                    if ratio <= bound { "met" } else { "not met" }
                );
            }
            let culling: Vec<String> = (options.light_counts.iter())
                .filter_map(|&n| {
                    let ms = at(path, &light_label(n))?.gpu_ms.iter().find(|(p, _)| p == "light culling")?.1;
                    Some(format!("{} {}", light_label(n), fmt_ms(ms)))
                })
                .collect();
            let culling = if culling.is_empty() { "no row culls".to_owned() } else { culling.join(", ") };
            let _ = writeln!(out, "light culling pass, {path} at {res} (GPU ms, median): {culling}");
        }
        if let (Some(culled), Some(forced)) = (at("forward", "culled"), at("forward", "forced")) {
            let own: Vec<&(String, f64)> =
                forced.gpu_ms.iter().filter(|(p, _)| !culled.gpu_ms.iter().any(|(c, _)| c == p)).collect();
            let own_ms: f64 = own.iter().map(|(_, ms)| ms).sum();
            let names = if own.is_empty() {
                "none".to_owned()
            } else {
                own.iter().map(|(p, _)| p.as_str()).collect::<Vec<_>>().join(", ")
            };
            let bound = forced.frame_ms - own_ms;
            let f = forced.frame_rounds;
            let bound_rounds = coal_engine::bench_stats::Spread {
                min: f.min - own_ms,
                median: f.median - own_ms,
                max: f.max - own_ms,
            };
            let judged = if culled.rounds < 2 || forced.rounds < 2 {
                "not judged: one round each has no spread".to_owned()
            } else if culled.frame_rounds.overlaps(&bound_rounds) {
                format!("within noise ({} vs {})", culled.frame_rounds, bound_rounds)
            } else if culled.frame_ms <= bound {
                "yes".to_owned()
            } else {
                "no".to_owned()
            };
            let _ = writeln!(
                out,
                "culled vs forced, {res}: culled {} ms, forced {} ms a frame; forced-only passes ({names}) {} GPU ms; \
                 culled <= forced - forced passes' time: {} <= {}: {judged}",
                fmt_ms(culled.frame_ms),
                fmt_ms(forced.frame_ms),
                fmt_ms(own_ms),
                fmt_ms(culled.frame_ms),
                fmt_ms(bound),
            );
        }
    }
    let _ = writeln!(out, "took {seconds:.0} s");
    out
}

/// Whether `fast` beats `slow`: yes or no with the ratio and its range, or "within noise" when
/// their rounds' spreads overlap.
fn verdict(fast: &coal_engine::bench_stats::Spread, slow: &coal_engine::bench_stats::Spread) -> String {
    let ratio = coal_engine::bench_stats::ratio(fast, slow);
    if fast.overlaps(slow) {
        ratio
    } else if fast.median < slow.median {
        format!("yes, the other is {ratio}")
    } else {
        format!("no, it is {}", coal_engine::bench_stats::ratio(slow, fast))
    }
}
