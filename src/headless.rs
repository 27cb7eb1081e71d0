//! `coal render`: a scene rendered with no window, read back and written as a PNG.

use crate::scenes::{demo_scene, model_scene, scene_file, LoadedScene};
use crate::CliError;
use coal_engine::settings::RenderSettings;
use coal_vk::context::{Device, DeviceDesc, Instance, InstanceDesc, MessageLog, Validation};
use coal_vk::pipelines::PipelineCache;
use coal_vk::readback::ReadbackImage;
use coal_vk::renderer::{FrameTarget, Renderer};
use coal_vk::sync::ImageAccess;
use coal_vk::targets::HeadlessTarget;
use coal_vk::{vk, ShaderLibrary};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// What `coal render` was asked to do.
#[derive(Clone, Debug)]
pub struct RenderOptions {
    /// A model to render alone.
    pub obj: Option<PathBuf>,
    /// A scene file to render; the demo scene when neither this nor `obj` is given.
    pub scene: Option<PathBuf>,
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
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            obj: None,
            scene: None,
            out: None,
            size: (256, 256),
            frames: 1,
            format: vk::Format::R8G8B8A8_SRGB,
            validation: Validation::from_env(),
            settings: RenderSettings::default(),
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
}

/// Loads what the options name: a model, a scene file, or the demo scene.
pub fn load_scene(obj: Option<&Path>, scene: Option<&Path>) -> Result<LoadedScene, CliError> {
    match (obj, scene) {
        (Some(_), Some(_)) => Err(CliError::Input("give either --obj or --scene, not both".into())),
        (Some(path), None) => model_scene(path),
        (None, Some(path)) => scene_file(path, &|_| {}),
        (None, None) => demo_scene(),
    }
}

/// Renders a loaded scene headless and reads the last frame back. The device is destroyed
/// before this returns, so the message log includes leak reports.
pub fn render_scene(scene: &mut LoadedScene, options: &RenderOptions) -> Result<RenderOutput, CliError> {
    let instance =
        Instance::new(&InstanceDesc { validation: options.validation, surface_extensions: Vec::new() })?;
    let messages = instance.messages();
    let validated = instance.validation_enabled();
    let device = Device::new(instance, &DeviceDesc::from_env())?;
    let image = {
        let mut renderer = Renderer::new(
            &device,
            ShaderLibrary::builtin(),
            PipelineCache::new(&device, PipelineCache::default_path())?,
        )?;
        renderer.upload(&scene.scene.assets)?;
        renderer.settings = options.settings.clone();
        let (width, height) = options.size;
        let mut target = HeadlessTarget::new(&device, width, height, options.format)?;
        for frame in 0..options.frames.max(1) {
            // Headless frames advance time at a fixed 60 Hz, so renders are reproducible.
            if frame > 0 {
                scene.update(1.0 / 60.0);
            }
            let frame = scene.frame(width as f32 / height as f32);
            renderer.begin_frame()?;
            renderer.render(
                &frame,
                &FrameTarget {
                    color: target.target(),
                    before: target.access,
                    after: ImageAccess::TransferSrc,
                    wait: None,
                    signal: None,
                },
            )?;
            target.access = ImageAccess::TransferSrc;
        }
        target.read(&device)?
    };
    drop(device);
    Ok(RenderOutput { image, warnings: scene.warnings.clone(), messages, validated })
}

/// The whole `coal render` command: load, render, write the PNG, check validation.
pub fn run(options: &RenderOptions) -> Result<RenderOutput, CliError> {
    let mut scene = load_scene(options.obj.as_deref(), options.scene.as_deref())?;
    for w in &scene.warnings {
        eprintln!("warning: {w}");
    }
    let output = render_scene(&mut scene, options)?;
    if let Some(path) = &options.out {
        let rgba = output.image.to_rgba8();
        image::save_buffer(path, &rgba, output.image.width, output.image.height, image::ColorType::Rgba8)
            .map_err(|e| CliError::Input(format!("{}: cannot write the image: {e}", path.display())))?;
    }
    let errors = output.messages.error_count();
    if errors > 0 {
        for m in output.messages.errors().iter().take(5) {
            eprintln!("validation: [{}] {}", m.id, m.text);
        }
        return Err(CliError::Validation(errors));
    }
    Ok(output)
}
