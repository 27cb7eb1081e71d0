//! The render loop both benchmarks time: `coal render`'s loop (the update thread extracting frame
//! N+1 while the main thread plans, records and submits frame N, two frames in flight) with the
//! profiler recording only the timed frames.

use crate::trace::Trace;
use coal_engine::profile::Profiler;
use coal_engine::settings::RenderSettings;
use coal_runtime::pipelining::UpdateThread;
use coal_runtime::scenes::LoadedScene;
use coal_runtime::CliError;
use coal_vk::context::{Device, DeviceDesc, Instance, InstanceDesc, MessageLog, Validation};
use coal_vk::pipelines::PipelineCache;
use coal_vk::readback::ReadbackImage;
use coal_vk::renderer::Renderer;
use coal_vk::targets::HeadlessTarget;
use coal_vk::{vk, ShaderLibrary};
use std::sync::Arc;

/// The span around each `Renderer::begin_frame` of a timed frame: the wait for a free frame
/// slot and the read-back of its GPU timestamps.
pub const BEGIN_FRAME_SPAN: &str = "bench: begin frame";

/// A renderer with one scene's assets uploaded and a headless RGBA8 sRGB target.
pub struct Session {
    // Declared before the device so they are destroyed first.
    renderer: Renderer,
    target: HeadlessTarget,
    device: Arc<Device>,
    messages: Arc<MessageLog>,
    validated: bool,
    profiler: Profiler,
}

impl Session {
    /// Opens the device (validation as `COAL_VALIDATION` and the build say) and uploads `scene`'s
    /// assets; frames go to a `size` target.
    pub fn new(scene: &LoadedScene, size: (u32, u32)) -> Result<Session, CliError> {
        let instance = Instance::new(&InstanceDesc {
            validation: Validation::from_env(),
            surface_extensions: Vec::new(),
        })?;
        let messages = instance.messages();
        let validated = instance.validation_enabled();
        let device = Device::new(instance, &DeviceDesc::from_env())?;
        let workers = std::thread::available_parallelism().map_or(2, |n| n.get());
        let mut renderer = Renderer::with_workers(
            &device,
            ShaderLibrary::builtin(),
            PipelineCache::new(&device, PipelineCache::default_path())?,
            workers,
        )?;
        renderer.upload(&scene.scene.assets)?;
        let profiler = Profiler::new();
        profiler.name_thread("main (plan, record, submit)");
        renderer.profiler = profiler.clone();
        let target = HeadlessTarget::new(&device, size.0, size.1, vk::Format::R8G8B8A8_SRGB)?;
        Ok(Session { renderer, target, device, messages, validated, profiler })
    }

    /// Uploads `scene`'s assets in place of the previous scene's (a reloaded file may number
    /// them differently).
    pub fn upload(&mut self, scene: &LoadedScene) -> Result<(), CliError> {
        Ok(self.renderer.upload(&scene.scene.assets)?)
    }

    /// The Vulkan device's name.
    pub fn device_name(&self) -> String {
        self.device.name()
    }

    /// The target's size.
    pub fn size(&self) -> (u32, u32) {
        let e = self.target.color.extent();
        (e.width, e.height)
    }

    /// Renders into a new `size` target from now on.
    pub fn resize(&mut self, size: (u32, u32)) -> Result<(), CliError> {
        if self.size() != size {
            // The old target may still be in a frame in flight.
            self.device.wait_idle()?;
            self.target = HeadlessTarget::new(&self.device, size.0, size.1, vk::Format::R8G8B8A8_SRGB)?;
        }
        Ok(())
    }

    /// Renders `warmup` then `frames` frames of `scene` with `settings`, advancing it by `dt`
    /// seconds a frame (0 keeps it still), and returns the capture of the timed frames: a frame
    /// marker at the start of each and one after the last, their CPU spans and, once every frame
    /// has retired, their GPU passes. Warm-up frames pay the driver's first-use costs (lavapipe
    /// compiles a pipeline's shaders at its first draw) and let the pipeline fill.
    pub fn run(
        &mut self,
        scene: &mut LoadedScene,
        settings: &RenderSettings,
        warmup: u32,
        frames: u32,
        dt: f32,
    ) -> Result<Trace, CliError> {
        self.renderer.settings = settings.clone();
        let (width, height) = self.size();
        let aspect = width as f32 / height as f32;
        let total = warmup + frames.max(1);
        let owned = std::mem::replace(scene, LoadedScene::empty());
        let updates = UpdateThread::spawn(owned, self.profiler.clone());
        updates.request(0.0, aspect);
        let result = (|| -> Result<(), CliError> {
            for index in 0..total {
                let frame =
                    updates.receive().ok_or_else(|| CliError::Input("the update thread stopped".into()))?;
                if index == warmup {
                    self.profiler.start();
                }
                self.profiler.frame_marker(u64::from(index.saturating_sub(warmup)));
                {
                    // The renderer's own "wait for frame slot" span misses part of the wait: on
                    // lavapipe, reading the slot's timestamps back blocks until the queue is idle.
                    let _span = self.profiler.span(BEGIN_FRAME_SPAN);
                    self.renderer.begin_frame()?;
                }
                if index + 1 < total {
                    updates.request(dt, aspect);
                }
                self.renderer.render(&frame, &self.target.frame_target())?;
                self.target.rendered();
            }
            // Closes the last frame's window, so the waits for the frames in flight below are
            // not counted as its CPU time.
            self.profiler.frame_marker(u64::from(frames.max(1)));
            self.renderer.finish()?;
            Ok(())
        })();
        self.profiler.stop();
        if let Some(back) = updates.join() {
            *scene = back;
        }
        result?;
        Trace::parse(&self.profiler.to_chrome_json()).map_err(CliError::Input)
    }

    /// The last frame's image.
    pub fn read(&mut self) -> Result<ReadbackImage, CliError> {
        Ok(self.target.read(&self.device)?)
    }

    /// Destroys the device and reports what the validation layer said: an error if it reported
    /// errors (leaks at shutdown included), a line on stderr either way when it was on.
    pub fn close(self) -> Result<(), CliError> {
        let Session { renderer, target, device, messages, validated, profiler: _ } = self;
        drop(renderer);
        drop(target);
        drop(device);
        if !validated {
            return Ok(());
        }
        coal_runtime::check_validation(&messages)
    }
}
