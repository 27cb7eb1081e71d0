//! `coal render`: a scene rendered with no window, read back and written as a PNG.

use crate::pipelining::UpdateThread;
use crate::scenes::{demo_scene, model_scene, scene_file, LoadedScene};
use crate::CliError;
use coal_engine::profile::Profiler;
use coal_engine::settings::RenderSettings;
use coal_vk::context::{Device, DeviceDesc, Instance, InstanceDesc, MessageLog, Validation};
use coal_vk::pipelines::PipelineCache;
use coal_vk::readback::ReadbackImage;
use coal_vk::renderer::Renderer;
use coal_vk::targets::HeadlessTarget;
use coal_vk::{vk, ShaderLibrary};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// What `coal render` was asked to do.
#[derive(Clone, Debug)]
pub struct RenderOptions {
    /// A model to render alone (OBJ or glTF, by extension).
    pub model: Option<PathBuf>,
    /// A scene file to render; the demo scene when neither this, `model` nor `script` is given.
    pub scene: Option<PathBuf>,
    /// A Lua script that builds the scene and drives it each frame.
    pub script: Option<PathBuf>,
    /// Where to write the PNG; nothing is written when `None`.
    pub out: Option<PathBuf>,
    /// Image size in pixels.
    pub size: (u32, u32),
    /// Frames to render (the last one is written).
    pub frames: u32,
    /// Colour format of the target.
    pub format: vk::Format,
    /// Validation layer policy.
    pub validation: Validation,
    /// Render settings (`--set`).
    pub settings: RenderSettings,
    /// Write a Chrome trace of the frames here.
    pub trace: Option<PathBuf>,
    /// Threads recording secondary command buffers.
    pub workers: usize,
    /// Count each colour image's NaN and infinite texels on the device after its last writer (a
    /// compute pass each), and fail with [`CliError::NotFinite`] naming that writer.
    pub check_finite: bool,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            model: None,
            scene: None,
            script: None,
            out: None,
            size: (256, 256),
            frames: 1,
            format: vk::Format::R8G8B8A8_SRGB,
            validation: Validation::from_env(),
            settings: RenderSettings::default(),
            trace: None,
            workers: std::thread::available_parallelism().map_or(2, |n| n.get()),
            check_finite: false,
        }
    }
}

/// What a render produced.
pub struct RenderOutput {
    /// The last frame.
    pub image: ReadbackImage,
    /// Non-fatal problems (missing textures...).
    pub warnings: Vec<String>,
    /// Every validation message, readable after the device is gone.
    pub messages: Arc<MessageLog>,
    /// Whether the validation layer was on.
    pub validated: bool,
    /// What the last frame recorded (passes, secondaries, draws).
    pub stats: coal_vk::renderer::FrameStats,
}

/// Loads what the options name: a model, a scene file, or the demo scene.
pub fn load_scene(model: Option<&Path>, scene: Option<&Path>) -> Result<LoadedScene, CliError> {
    load_any(model, scene, None)
}

/// [`load_scene`], or a scene a Lua script builds: at most one of the three may be given.
pub fn load_any(
    model: Option<&Path>,
    scene: Option<&Path>,
    script: Option<&Path>,
) -> Result<LoadedScene, CliError> {
    match (model, scene, script) {
        (Some(path), None, None) => model_scene(path),
        (None, Some(path), None) => scene_file(path, &|_| {}),
        (None, None, Some(path)) => crate::scenes::script_scene(path),
        (None, None, None) => demo_scene(),
        _ => Err(CliError::Input("give at most one of --model, --scene and --script".into())),
    }
}

/// Renders a loaded scene headless and reads the last frame back. The device is destroyed
/// before this returns, so the message log includes leak reports.
pub fn render_scene(scene: &mut LoadedScene, options: &RenderOptions) -> Result<RenderOutput, CliError> {
    let profiler = Profiler::new();
    if options.trace.is_some() {
        profiler.start();
    }
    profiler.name_thread("main (plan, record, submit)");
    let instance =
        Instance::new(&InstanceDesc { validation: options.validation, surface_extensions: Vec::new() })?;
    let messages = instance.messages();
    let validated = instance.validation_enabled();
    let device = Device::new(instance, &DeviceDesc::from_env())?;
    coal_vk::test_hooks::leak_if("COAL_TEST_LEAK", &device);
    coal_vk::test_hooks::warn_if("COAL_TEST_WARNING", &device);
    // A failed render still reports what the layer saw (after the device is gone, so leaks are
    // counted): every command that opened a device prints the validation summary.
    let rendered = (|| -> Result<(ReadbackImage, coal_vk::renderer::FrameStats), CliError> {
        let mut renderer = Renderer::with_workers(
            &device,
            ShaderLibrary::builtin(),
            PipelineCache::new(&device, PipelineCache::default_path())?,
            options.workers,
        )?;
        renderer.upload(&scene.scene.assets)?;
        renderer.settings = crate::scenes::effective_settings(&scene.settings, &options.settings);
        renderer.profiler = profiler.clone();
        // Each colour image is checked on the device right after its last writer.
        renderer.settings.check_finite = options.check_finite;
        let (width, height) = options.size;
        let aspect = width as f32 / height as f32;
        let mut target = HeadlessTarget::new(&device, width, height, options.format)?;
        let frames = options.frames.max(1);
        // The scene moves to the update thread for the loop and comes back after it.
        let owned = std::mem::replace(scene, LoadedScene::empty());
        let updates = UpdateThread::spawn(owned, profiler.clone());
        updates.request(0.0, aspect);
        let result = (|| -> Result<coal_vk::renderer::FrameStats, CliError> {
            for index in 0..frames {
                let frame =
                    updates.receive().ok_or_else(|| CliError::Input("the update thread stopped".into()))?;
                profiler.frame_marker(index as u64);
                renderer.begin_frame()?;
                // Headless frames advance time at a fixed 60 Hz, so renders are reproducible;
                // the next frame's update runs while this one is planned and recorded.
                if index + 1 < frames {
                    updates.request(1.0 / 60.0, aspect);
                }
                renderer.render(&frame, &target.frame_target())?;
                target.rendered();
            }
            renderer.finish()?;
            if options.check_finite {
                for (pass, count) in renderer.finite_counts()? {
                    if count > 0 {
                        return Err(CliError::NotFinite { pass, count: count as usize });
                    }
                }
            }
            Ok(renderer.stats().clone())
        })();
        if let Some(back) = updates.join() {
            *scene = back;
        }
        let stats = result?;
        let image = target.read(&device)?;
        if options.check_finite {
            let count = non_finite_pixels(&image);
            if count > 0 {
                return Err(CliError::NotFinite { pass: "output".into(), count });
            }
        }
        Ok((image, stats))
    })();
    drop(device);
    let (image, stats) = match rendered {
        Ok(rendered) => rendered,
        Err(e) => {
            messages.report_to_stderr();
            return Err(e);
        }
    };
    if let Some(path) = &options.trace {
        profiler.stop();
        profiler
            .write_chrome_trace(path)
            .map_err(|e| CliError::Input(format!("{}: cannot write the trace: {e}", path.display())))?;
    }
    Ok(RenderOutput { image, warnings: scene.warnings.clone(), messages, validated, stats })
}

/// Pixels with a NaN or infinite channel.
pub fn non_finite_pixels(image: &ReadbackImage) -> usize {
    image.to_f32().iter().filter(|p| p.iter().any(|c| !c.is_finite())).count()
}

/// The whole `coal render` command: load, render, write the PNG, check validation.
pub fn run(options: &RenderOptions) -> Result<RenderOutput, CliError> {
    let mut scene = load_any(options.model.as_deref(), options.scene.as_deref(), options.script.as_deref())?;
    for w in &scene.warnings {
        eprintln!("warning: {w}");
    }
    let output = render_scene(&mut scene, options)?;
    if let Some(path) = &options.out {
        let rgba = output.image.to_rgba8();
        image::save_buffer(path, &rgba, output.image.width, output.image.height, image::ColorType::Rgba8)
            .map_err(|e| CliError::Input(format!("{}: cannot write the image: {e}", path.display())))?;
    }
    if output.validated {
        crate::check_validation(&output.messages)?;
    }
    Ok(output)
}
