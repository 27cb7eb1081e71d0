//! `coal bench soak`: the demo scene, driven by Lua scripts that move things and spawn and
//! despawn entities, rendered for thousands of frames while the device's live objects and the
//! process's resident memory are sampled. Everything should stay flat after a warm-up: a growth
//! is a leak to fix, not a figure to report.
//!
//! Headless, the counters are sampled with the device idle (after [`Device::wait_idle`], which
//! also runs every due deferred destruction), so each sample is the same steady state and the
//! device counters must match exactly. Through the editor (`--editor`) they come out of the
//! editor's `--report` JSON, written at the end of each frame while frames are in flight; there a
//! sample is the largest value over a window of frames, which covers the shadow-map panel's
//! periodic captures (their staging buffers come and go every few frames).

use coal_engine::glam::Vec3;
use coal_engine::profile::Profiler;
use coal_engine::scene::{Name, Transform};
use coal_runtime::headless::load_scene;
use coal_runtime::pipelining::UpdateThread;
use coal_runtime::scenes::{assets_dir, LoadedScene};
use coal_runtime::CliError;
use coal_vk::context::{
    resident_bytes, Device, DeviceDesc, Instance, InstanceDesc, MessageLog, ResourceCounts, Validation,
};
use coal_vk::pipelines::PipelineCache;
use coal_vk::renderer::Renderer;
use coal_vk::resources::{Buffer, BufferDesc};
use coal_vk::targets::HeadlessTarget;
use coal_vk::{vk, ShaderLibrary};
use std::fmt::Write as _;
use std::sync::Arc;

/// What a soak run does.
#[derive(Clone, Debug)]
pub struct SoakOptions {
    /// Frames to render.
    pub frames: u32,
    /// Output size (headless) or window size (editor).
    pub size: (u32, u32),
    /// The frame after which everything should have reached its steady state: the first
    /// shadow maps, transient images and per-frame sets exist, the fountain's drops have
    /// reached their largest number, and egui's font atlas has its glyphs.
    pub warm_up: u32,
    /// Sample the counters every this many frames as well (0: only after warm-up and at the end).
    pub every: u32,
    /// Headless: upload fresh copies of the scene's assets every this many frames (0: never),
    /// so the creation, upload passes and deferred destruction of meshes, textures and
    /// material sets run too.
    pub reupload_every: u32,
    /// Run through the editor's window (`coal edit`) instead of headless.
    pub editor: bool,
    /// Validation layer policy.
    pub validation: Validation,
    /// Test hook: keep one more small buffer alive every frame, the way an unbounded cache
    /// leaks, to show that the soak catches a leak (never set outside tests).
    pub leak_per_frame: bool,
}

impl Default for SoakOptions {
    fn default() -> Self {
        SoakOptions {
            frames: 5000,
            size: (128, 128),
            warm_up: 100,
            every: 1000,
            reupload_every: 500,
            editor: false,
            validation: Validation::from_env(),
            leak_per_frame: false,
        }
    }
}

/// The counters at one frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Sample {
    /// Frames rendered when it was taken.
    pub frame: u32,
    /// The device's live objects.
    pub counts: ResourceCounts,
    /// The process's resident memory, in bytes.
    pub resident: Option<u64>,
}

/// One counter's warm-up and end values and whether it stayed flat.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Verdict {
    /// The counter.
    pub name: &'static str,
    /// Its value after warm-up.
    pub warm: u64,
    /// Its value at the end.
    pub end: u64,
    /// How far above `warm` the end may be and still count as flat.
    pub tolerance: u64,
}

impl Verdict {
    /// Whether the end is within the tolerance of the warm-up value.
    pub fn flat(&self) -> bool {
        self.end <= self.warm + self.tolerance
    }
}

/// What a soak run measured.
#[derive(Clone, Debug)]
pub struct SoakReport {
    /// What ran (headless or editor, size, device).
    pub what: String,
    /// The samples in frame order; the first is the warm-up one, the last the end.
    pub samples: Vec<Sample>,
    /// Failing validation messages (errors and warnings not allowed), when the layer was on.
    pub validation: Option<usize>,
}

/// Resident memory may grow this much past warm-up and still count as flat: the allocator keeps
/// freed pages and the driver's and validation layer's caches settle in steps, so RSS moves by
/// a few MiB either way on runs without any leak (see the README's soak figures); a leak of a
/// kilobyte a frame adds 5 MB over 5,000 frames and shows. The device counters get no
/// tolerance: their samples are taken in the same steady state each time.
pub const RESIDENT_TOLERANCE: u64 = 8 << 20;

impl SoakReport {
    /// The sample after warm-up.
    pub fn warm(&self) -> &Sample {
        &self.samples[0]
    }

    /// The last sample.
    pub fn end(&self) -> &Sample {
        &self.samples[self.samples.len() - 1]
    }

    /// Every counter's warm-up and end values.
    pub fn verdicts(&self) -> Vec<Verdict> {
        let (warm, end) = (self.warm(), self.end());
        let mut out: Vec<Verdict> = warm
            .counts
            .fields()
            .iter()
            .zip(end.counts.fields())
            .map(|(&(name, warm), (_, end))| Verdict { name, warm, end, tolerance: 0 })
            .collect();
        if let (Some(warm), Some(end)) = (warm.resident, end.resident) {
            out.push(Verdict { name: "resident_bytes", warm, end, tolerance: RESIDENT_TOLERANCE });
        }
        out
    }

    /// The counters that grew past their tolerance.
    pub fn growing(&self) -> Vec<Verdict> {
        self.verdicts().into_iter().filter(|v| !v.flat()).collect()
    }
}

impl std::fmt::Display for SoakReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "soak: {}", self.what)?;
        let mut header = format!("{:>7}", "frame");
        for (name, _) in ResourceCounts::default().fields() {
            let _ = write!(header, " {name:>15}");
        }
        writeln!(f, "{header} {:>15}", "resident_bytes")?;
        for s in &self.samples {
            let mut row = format!("{:>7}", s.frame);
            for (_, v) in s.counts.fields() {
                let _ = write!(row, " {v:>15}");
            }
            let rss = s.resident.map_or("-".into(), |b| b.to_string());
            writeln!(f, "{row} {rss:>15}")?;
        }
        let (warm, end) = (self.warm().frame, self.end().frame);
        writeln!(f, "from frame {warm} (after warm-up) to frame {end}:")?;
        for v in self.verdicts() {
            let tolerance =
                if v.tolerance > 0 { format!(" (tolerance {})", v.tolerance) } else { String::new() };
            writeln!(
                f,
                "  {:<16} {:>12} -> {:>12}  {}{tolerance}",
                v.name,
                v.warm,
                v.end,
                if v.flat() { "FLAT" } else { "GROWING" }
            )?;
        }
        if let Some(failures) = self.validation {
            writeln!(f, "validation: {failures} failing messages")?;
        }
        Ok(())
    }
}

/// The frames at which samples are taken: after warm-up, every `every` frames, and the last.
fn checkpoints(options: &SoakOptions) -> Vec<u32> {
    let frames = options.frames.max(1);
    let warm = options.warm_up.clamp(1, frames);
    let mut at = vec![warm];
    if let Some(intervals) = frames.checked_div(options.every) {
        at.extend((1..=intervals).map(|k| k * options.every).filter(|&f| f > warm));
    }
    if at.last() != Some(&frames) {
        at.push(frames);
    }
    at
}

/// The demo scene with scripts attached: Spot spins, the warm lamp circles, and a fountain
/// spawns a falling cube every half second and despawns it at the ground.
pub fn soak_scene() -> Result<LoadedScene, CliError> {
    let mut loaded = load_scene(None, None)?;
    let scripts = assets_dir().join("scripts");
    for (entity, script) in [("Spot", "spin.lua"), ("Warm lamp", "orbit_lamp.lua")] {
        let world = &mut loaded.scene.world;
        let found = world.query::<&Name>().iter().find(|(_, n)| n.0 == entity).map(|(e, _)| e);
        let e = found.ok_or_else(|| CliError::Input(format!("the demo scene has no entity {entity:?}")))?;
        world
            .insert_one(e, coal_lua::Script::new(scripts.join(script)))
            .map_err(|e| CliError::Input(format!("cannot attach {script}: {e}")))?;
    }
    let fountain = loaded
        .scene
        .spawn_node(Transform { translation: Vec3::new(0.6, 2.0, -0.8), ..Transform::IDENTITY }, None)
        .map_err(|e| CliError::Input(format!("cannot spawn the fountain: {e}")))?;
    let world = &mut loaded.scene.world;
    let _ = world
        .insert(fountain, (Name("Fountain".into()), coal_lua::Script::new(scripts.join("fountain.lua"))));
    loaded.scripts = Some(coal_lua::ScriptHost::default());
    // One update before the upload: the scripts' top levels run at their first update and
    // create the fountain's cube and material, which the renderer must hold from the start.
    loaded.update(1.0 / 60.0);
    Ok(loaded)
}

/// Runs the soak headless or through the editor, as `options` say.
pub fn run(options: &SoakOptions) -> Result<SoakReport, CliError> {
    if options.editor {
        run_editor(options)
    } else {
        run_headless(options)
    }
}

/// Renders the soak scene headless for `options.frames` frames (two in flight, the update on
/// its own thread, as `coal render` does) and samples the counters at [`checkpoints`].
pub fn run_headless(options: &SoakOptions) -> Result<SoakReport, CliError> {
    let scene = soak_scene()?;
    let instance =
        Instance::new(&InstanceDesc { validation: options.validation, surface_extensions: Vec::new() })?;
    let messages = instance.messages();
    let validated = instance.validation_enabled();
    let device = Device::new(instance, &DeviceDesc::from_env())?;
    let what = format!(
        "headless, {}x{}, {} frames, {}",
        options.size.0,
        options.size.1,
        options.frames.max(1),
        device.name()
    );
    let samples = render_frames(&device, scene, options)?;
    drop(device);
    Ok(SoakReport { what, samples, validation: validated.then(|| counts_of(&messages)) })
}

fn counts_of(messages: &MessageLog) -> usize {
    messages.report_to_stderr()
}

/// `assets` with every mesh and texture copied into data of its own: the renderer keeps what it
/// already holds (the same `Arc`), so only fresh copies make an upload create, fill and retire
/// every buffer and image again, the churn the soak is after.
fn fresh_copies(assets: &coal_engine::frame::SceneAssets) -> coal_engine::frame::SceneAssets {
    let mut copy = assets.clone();
    copy.meshes = assets.meshes.iter().map(|m| Arc::new((**m).clone())).collect();
    copy.textures = assets.textures.iter().map(|t| Arc::new((**t).clone())).collect();
    copy
}

fn render_frames(
    device: &Arc<Device>,
    scene: LoadedScene,
    options: &SoakOptions,
) -> Result<Vec<Sample>, CliError> {
    let workers = std::thread::available_parallelism().map_or(2, |n| n.get());
    let mut renderer = Renderer::with_workers(
        device,
        ShaderLibrary::builtin(),
        PipelineCache::new(device, PipelineCache::default_path())?,
        workers,
    )?;
    let assets = scene.scene.assets.clone();
    renderer.upload(&assets)?;
    let (width, height) = options.size;
    let aspect = width as f32 / height as f32;
    let mut target = HeadlessTarget::new(device, width, height, vk::Format::R8G8B8A8_SRGB)?;
    let frames = options.frames.max(1);
    let at = checkpoints(options);
    let mut samples = Vec::with_capacity(at.len());
    let mut leaked = Vec::new();
    let updates = UpdateThread::spawn(scene, Profiler::new());
    updates.request(0.0, aspect);
    let result = (|| -> Result<(), CliError> {
        for index in 0..frames {
            let frame =
                updates.receive().ok_or_else(|| CliError::Input("the update thread stopped".into()))?;
            renderer.begin_frame()?;
            if index + 1 < frames {
                updates.request(1.0 / 60.0, aspect);
            }
            if options.reupload_every > 0 && index > 0 && index % options.reupload_every == 0 {
                renderer.upload(&fresh_copies(&assets))?;
            }
            renderer.render(&frame, &target.frame_target())?;
            target.rendered();
            if options.leak_per_frame {
                leaked.push(Buffer::new(
                    device,
                    BufferDesc::upload(256, vk::BufferUsageFlags::UNIFORM_BUFFER).name("soak leak"),
                )?);
            }
            let done = index + 1;
            if at.contains(&done) {
                // Idle, with every retired object destroyed: each sample is the same steady
                // state (both frame slots hold their last frame's sets and transients).
                device.wait_idle()?;
                samples.push(Sample {
                    frame: done,
                    counts: device.resource_counts(),
                    resident: resident_bytes(),
                });
            }
        }
        Ok(())
    })();
    let _ = updates.join();
    drop(leaked);
    result?;
    renderer.finish()?;
    Ok(samples)
}

/// Frames of the editor each sample takes the largest value over (see the module docs): the
/// shadow-map panel captures every half second or so, a few frames on lavapipe.
pub const EDITOR_WINDOW: u32 = 30;

/// Runs `coal edit` in this process on the demo scene with the shadow-map and render-graph
/// panels on screen, and samples the counters from its report.
pub fn run_editor(options: &SoakOptions) -> Result<SoakReport, CliError> {
    use std::sync::atomic::{AtomicBool, Ordering};
    let dir = std::env::temp_dir().join(format!("coal-soak-editor-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let config = dir.join("config");
    std::fs::create_dir_all(&config).map_err(|e| CliError::Input(format!("{}: {e}", config.display())))?;
    // The default layout shows the shadow maps but keeps the render graph behind the
    // inspector: bring it to the front, so both panels draw every frame.
    let mut dock = coal_editor::ui::default_layout();
    if let Some(path) = dock.find_tab(&coal_editor::Tab::RenderGraph) {
        let _ = dock.set_active_tab(path);
    }
    let layout = ron::to_string(&dock).map_err(|e| CliError::Input(format!("layout: {e}")))?;
    std::fs::write(config.join("editor-layout.ron"), layout)
        .map_err(|e| CliError::Input(format!("{}: {e}", config.display())))?;
    let report_path = dir.join("report.json");
    let frames = options.frames.max(1);
    let done = Arc::new(AtomicBool::new(false));
    // Reads every report the editor writes (once a frame) until it exits.
    let poller = {
        let (done, path) = (done.clone(), report_path.clone());
        std::thread::spawn(move || {
            let mut seen: Vec<Sample> = Vec::new();
            loop {
                let finished = done.load(Ordering::Acquire);
                if let Some(sample) = read_report(&path) {
                    if seen.last().is_none_or(|s| s.frame < sample.frame) {
                        seen.push(sample);
                    }
                }
                if finished {
                    return seen;
                }
                std::thread::sleep(std::time::Duration::from_millis(5));
            }
        })
    };
    let result = coal_editor::run(&coal_editor::EditOptions {
        scene: Some(coal_runtime::scenes::demo_scene_path()),
        size: options.size,
        frames: Some(frames),
        screenshot: None,
        validation: options.validation,
        settings: coal_editor::editor_settings::<&str>(&[]).unwrap_or_default(),
        vsync: false,
        trace: None,
        report: Some(report_path),
        config_dir: Some(config),
        bench: false,
        select: None,
        exercise: Default::default(),
        bench_idle: None,
        shader_dir: None,
    });
    done.store(true, Ordering::Release);
    let seen = poller.join().unwrap_or_default();
    let _ = std::fs::remove_dir_all(&dir);
    let report = result.map_err(|e| match e {
        coal_editor::EditError::Validation(n) => CliError::Validation(n),
        coal_editor::EditError::Vulkan(v) => CliError::Gpu(v),
        other => CliError::Input(other.to_string()),
    })?;
    let samples = window_maxima(&seen, &checkpoints(options), EDITOR_WINDOW);
    if samples.len() < 2 {
        return Err(CliError::Input(format!(
            "the editor's report gave {} samples over {} frames: too few to compare",
            seen.len(),
            report.frames
        )));
    }
    Ok(SoakReport {
        what: format!(
            "editor (shadow-map and render-graph panels on screen), window {}x{}, {} frames",
            options.size.0, options.size.1, report.frames
        ),
        samples,
        validation: (options.validation != Validation::Off)
            .then_some(report.validation_errors + report.validation_warnings),
    })
}

/// One sample from the editor's report JSON (`counts` and `resident_bytes`, see write_report).
fn read_report(path: &std::path::Path) -> Option<Sample> {
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).ok()?).ok()?;
    let c = &json["counts"];
    let get = |k: &str| c[k].as_u64();
    Some(Sample {
        frame: json["frames"].as_u64()? as u32,
        counts: ResourceCounts {
            allocations: get("allocations")?,
            allocated_bytes: get("allocated_bytes")?,
            memory_blocks: get("memory_blocks")?,
            block_bytes: get("block_bytes")?,
            descriptor_sets: get("descriptor_sets")?,
            images: get("images")?,
            buffers: get("buffers")?,
            retired: get("retired")?,
        },
        resident: json["resident_bytes"].as_u64(),
    })
}

/// For each checkpoint, every counter's largest value over the `window` frames up to it (among
/// the frames seen); checkpoints with no frame seen in their window are left out.
fn window_maxima(seen: &[Sample], checkpoints: &[u32], window: u32) -> Vec<Sample> {
    checkpoints
        .iter()
        .filter_map(|&at| {
            let inside: Vec<&Sample> =
                seen.iter().filter(|s| s.frame <= at && s.frame + window > at).collect();
            let last = *inside.last()?;
            let max = |f: fn(&ResourceCounts) -> u64| inside.iter().map(|s| f(&s.counts)).max().unwrap_or(0);
            Some(Sample {
                frame: last.frame,
                counts: ResourceCounts {
                    allocations: max(|c| c.allocations),
                    allocated_bytes: max(|c| c.allocated_bytes),
                    memory_blocks: max(|c| c.memory_blocks),
                    block_bytes: max(|c| c.block_bytes),
                    descriptor_sets: max(|c| c.descriptor_sets),
                    images: max(|c| c.images),
                    buffers: max(|c| c.buffers),
                    retired: max(|c| c.retired),
                },
                resident: inside.iter().filter_map(|s| s.resident).max(),
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checkpoints_are_warm_up_every_interval_and_the_end() {
        let o = SoakOptions { frames: 5000, warm_up: 100, every: 1000, ..SoakOptions::default() };
        assert_eq!(checkpoints(&o), [100, 1000, 2000, 3000, 4000, 5000]);
        let o = SoakOptions { frames: 250, warm_up: 100, every: 0, ..SoakOptions::default() };
        assert_eq!(checkpoints(&o), [100, 250]);
        let o = SoakOptions { frames: 50, warm_up: 100, every: 10, ..SoakOptions::default() };
        assert_eq!(checkpoints(&o), [50]);
    }

    fn sample(frame: u32, buffers: u64) -> Sample {
        Sample { frame, counts: ResourceCounts { buffers, ..Default::default() }, resident: Some(1 << 20) }
    }

    #[test]
    fn a_counter_above_its_warm_up_value_is_growing() {
        let report = SoakReport {
            what: String::new(),
            samples: vec![sample(100, 7), sample(200, 8)],
            validation: None,
        };
        let growing = report.growing();
        assert_eq!(growing.len(), 1);
        assert_eq!((growing[0].name, growing[0].warm, growing[0].end), ("buffers", 7, 8));
        assert!(report.to_string().contains("GROWING"));
    }

    #[test]
    fn window_maxima_take_the_largest_value_in_each_window() {
        let seen: Vec<Sample> = (1..=10).map(|f| sample(f, if f % 3 == 0 { 5 } else { 4 })).collect();
        let maxima = window_maxima(&seen, &[4, 10], 3);
        assert_eq!(maxima.iter().map(|s| (s.frame, s.counts.buffers)).collect::<Vec<_>>(), [(4, 5), (10, 5)]);
    }
}
