//! The editor window: winit and a swapchain. Each frame is one render graph, one submission:
//! the scene into the viewport image, the UI's texture uploads, and the UI pass (egui's output
//! as Coal's UI display list, `ui_frame.rs`) drawing the panels onto the acquired window image
//! while sampling the viewport image, then the present. Everything on the device goes through
//! coal-vk: this crate names no Vulkan call.

mod reload;

use crate::console::Level;
use crate::document::Document;
use crate::files;
use crate::redraw::{IdleBench, Redraw, Throttle, PANEL_REFRESH};
use crate::ui::{Editor, PlayState, Request, Tab};
use coal_engine::profile::Profiler;
use coal_engine::settings::RenderSettings;
use coal_vk::context::{Device, MessageLog, Validation};
use coal_vk::renderer::{FrameTarget, Renderer, FRAMES_IN_FLIGHT};
use coal_vk::sync::ImageAccess;
use coal_vk::targets::{
    create_window_device, resize_before_present, AcquiredImage, Exercise, ExerciseScript, HeadlessTarget,
    Swapchain, SwapchainDesc, WindowDevice,
};
use coal_vk::VkError;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop, EventLoopProxy};
use winit::window::{Window, WindowId};

/// Frames `coal bench editor` leaves out at the start: egui adds glyphs to its font atlas in the
/// first frames, the pipelines are made, and the shadow-map previews start.
pub const BENCH_WARM_UP: u32 = 30;

/// The editor's render settings for `--set` assignments: the defaults with the ground grid on
/// (a view option of the editor; `--set grid=off` turns it off), then each assignment.
pub fn editor_settings<S: AsRef<str>>(
    assignments: &[S],
) -> Result<coal_engine::settings::RenderSettings, coal_engine::settings::SettingError> {
    let mut settings = coal_engine::settings::RenderSettings { grid: true, ..Default::default() };
    for a in assignments {
        settings.set(a.as_ref())?;
    }
    Ok(settings)
}

/// What `coal edit` was asked to do.
#[derive(Clone, Debug)]
pub struct EditOptions {
    /// The scene file to open (loaded on a thread while the window is up).
    pub scene: Option<PathBuf>,
    /// Initial window size.
    pub size: (u32, u32),
    /// Exit after this many frames rendered with the scene loaded.
    pub frames: Option<u32>,
    /// Write what the window shows after the last frame to this PNG (with `frames`).
    pub screenshot: Option<PathBuf>,
    /// Validation layer policy.
    pub validation: Validation,
    /// Render settings (`--set`).
    pub settings: RenderSettings,
    /// Present with vsync.
    pub vsync: bool,
    /// Write a Chrome trace of the whole session here on exit.
    pub trace: Option<PathBuf>,
    /// Write the editor's state as JSON here every frame (for tests driving the window).
    pub report: Option<PathBuf>,
    /// Keep the layout, recent files and recovery file here instead of the user's config folder.
    pub config_dir: Option<PathBuf>,
    /// Measure the UI's share of the frame and print it on exit (`coal bench editor`).
    pub bench: bool,
    /// Select the entity with this name once the scene has loaded.
    pub select: Option<String>,
    /// Window changes at given frames (the swapchain tests, as `coal view --exercise`);
    /// empty: none.
    pub exercise: ExerciseScript,
    /// With `bench`: after the timed frames, leave the editor idle this long and measure the
    /// CPU it uses ([`EditReport::idle`]).
    pub bench_idle: Option<Duration>,
    /// Compile the shaders from this folder and reload them live when a file there changes
    /// (`--shader-dir`; `COAL_SHADER_DIR` does the same when this is unset).
    pub shader_dir: Option<PathBuf>,
}

/// What an editor session did.
#[derive(Clone, Debug, Default)]
pub struct EditReport {
    /// Frames presented.
    pub frames: u32,
    /// Validation errors.
    pub validation_errors: usize,
    /// Validation warnings.
    pub validation_warnings: usize,
    /// Frames that drew nothing because the window had no area.
    pub skipped: u32,
    /// Swapchain rebuilds after the first creation.
    pub swapchain_rebuilds: u32,
    /// Times acquire or present reported the swapchain out of date or suboptimal.
    pub surface_reports: u32,
    /// Milliseconds per frame and per stage: min, median and max over the timed frames (with
    /// `bench`).
    pub timings: Vec<(String, coal_engine::bench_stats::Spread)>,
    /// With `bench_idle`: what the idle editor cost.
    pub idle: Option<crate::redraw::IdleFigure>,
}

/// Why the editor could not run.
#[derive(Debug, thiserror::Error)]
pub enum EditError {
    /// No window system, or the window could not be made.
    #[error("{0}")]
    Window(String),
    /// The device failed.
    #[error(transparent)]
    Vulkan(#[from] VkError),
    /// A file could not be written.
    #[error("{0}")]
    Io(String),
    /// The validation layer reported errors or warnings (status 3).
    #[error("the validation layer reported {0} message(s)")]
    Validation(usize),
    /// The editor panicked (a bug); the open scene went to the recovery file first.
    #[error("coal edit crashed: {0}")]
    Panic(String),
}

impl EditError {
    /// Whether the editor can go on after a frame failed with this error: the device and the
    /// window are still usable (a failed allocation, a shader that did not compile, a file that
    /// could not be written), as opposed to a lost device or a window system that went away.
    fn recoverable(&self) -> bool {
        match self {
            EditError::Vulkan(e @ VkError::Call { .. }) => !e.is_device_lost(),
            EditError::Vulkan(
                VkError::DeviceLost { .. } | VkError::Loading(_) | VkError::NoDevice(_) | VkError::Surface(_),
            ) => false,
            EditError::Vulkan(_) | EditError::Io(_) | EditError::Window(_) => true,
            EditError::Validation(_) | EditError::Panic(_) => false,
        }
    }
}

/// Frames in a row that may fail before the editor gives up (saving the scene to the recovery
/// file first): one failure is reported and survived, an endless series means the device is
/// not usable after all.
const MAX_FAILED_FRAMES: u32 = 30;

/// Bytes of meshes and texels a frame uploads at most (always at least one mesh or texture):
/// one 2048x2048 RGBA8 texture, so a large model arrives over many short frames instead of one
/// long one
/// (the README's *Loading large models* has the frame times this gives).
pub const UPLOAD_BUDGET: u64 = 2048 * 2048 * 4;

/// Runs the editor until its window closes (or `frames` have been rendered).
pub fn run(options: &EditOptions) -> Result<EditReport, EditError> {
    let has_display =
        ["DISPLAY", "WAYLAND_DISPLAY"].iter().any(|v| std::env::var_os(v).is_some_and(|s| !s.is_empty()));
    if !has_display {
        return Err(EditError::Window(
            "coal edit: no display (DISPLAY and WAYLAND_DISPLAY are unset); run it under a desktop or Xvfb"
                .into(),
        ));
    }
    let config = options.config_dir.clone().unwrap_or_else(files::config_dir);
    let event_loop = EventLoop::<FilesChanged>::with_user_event()
        .build()
        .map_err(|e| EditError::Window(format!("coal edit: cannot open the display ({e})")))?;
    let (editor, recovery) = prepare_editor(options, &config);
    let profiler = Profiler::new();
    if options.trace.is_some() {
        profiler.start();
    }
    profiler.name_thread("editor main (UI, plan, record, submit, present)");
    let mut app = Host {
        options: options.clone(),
        editor,
        ctx: egui::Context::default(),
        egui_state: None,
        gpu: None,
        error: None,
        messages: None,
        profiler,
        frames: 0,
        last: None,
        trace_frames: 0,
        trace_path: None,
        stage_samples: Vec::new(),
        bench_frames: 0,
        title: String::new(),
        attempts: 0,
        failures: 0,
        presenting: false,
        recovery: recovery.clone(),
        exercise: Exercise::new(&options.exercise),
        presented: 0,
        skipped: 0,
        swapchain: (0, 0),
        redraw: Redraw::default(),
        egui_delay: Duration::MAX,
        shadow_refresh: Throttle::new(PANEL_REFRESH),
        graph_refresh: Throttle::new(PANEL_REFRESH),
        idle: None,
        watch: None,
        watched: None,
        proxy: Some(event_loop.create_proxy()),
    };
    app.ctx.set_visuals(egui::Visuals::dark());
    event_loop
        .run_app(&mut app)
        .map_err(|e| EditError::Window(format!("coal edit: event loop failed: {e}")))?;
    app.gpu = None;
    save_layout(&config, &app.editor.dock);
    app.editor.state.remember_camera();
    app.editor.state.cameras.save();
    if app.error.is_none() {
        // A clean exit leaves no recovery file behind (unsaved changes were asked about).
        files::remove_recovery(&recovery);
    }
    if let Some(path) = &options.trace {
        app.profiler.stop();
        app.profiler
            .write_chrome_trace(path)
            .map_err(|e| EditError::Io(format!("{}: {e}", path.display())))?;
    }
    let mut report = EditReport {
        frames: app.frames,
        skipped: app.skipped,
        swapchain_rebuilds: app.swapchain.0,
        surface_reports: app.swapchain.1,
        idle: app.idle.and_then(|i| i.figure()),
        ..EditReport::default()
    };
    if app.bench_frames > 0 {
        report.timings = app
            .stage_samples
            .iter()
            .map(|(n, v)| (n.clone(), coal_engine::bench_stats::Spread::of(v)))
            .collect();
    }
    for e in app.editor.state.console.entries().iter().filter(|e| e.level >= Level::Warn) {
        eprintln!("{}: {}", e.level.label(), e.text);
    }
    if let Some(m) = &app.messages {
        report.validation_errors = m.error_count();
        report.validation_warnings = m.warning_count();
    }
    // The summary comes first, so a run that also failed otherwise still shows its messages.
    let failures = app.messages.as_ref().map(|m| m.report_to_stderr());
    if let Some(e) = app.error {
        return Err(e);
    }
    match failures {
        Some(failures @ 1..) => Err(EditError::Validation(failures)),
        _ => Ok(report),
    }
}

/// The editor with the user's recent files, cameras and layout, a recovery file offered if the
/// last session left one, and `options.scene` loading; with the recovery file's path.
fn prepare_editor(options: &EditOptions, config: &std::path::Path) -> (Editor, PathBuf) {
    let mut editor = Editor::new(Document::new(Default::default(), None), options.settings.clone());
    editor.state.recent = files::Recent::load(config.join("recent.txt"));
    editor.state.cameras = crate::ui::SavedCameras::load(config.join("editor-cameras.ron"));
    // Autosaves go to the data folder (the config folder too when a test gives one).
    let data = options.config_dir.clone().unwrap_or_else(files::data_dir);
    let recovery = data.join("recovery.scene.ron");
    if recovery.exists() {
        editor.state.offer_recovery(recovery.clone());
    }
    editor.state.recovery_path = Some(recovery.clone());
    if let Some(layout) = load_layout(config) {
        editor.dock = layout;
    }
    // Every panel the layout lost (an older layout file) comes back.
    for tab in Tab::ALL {
        editor.open_tab(tab);
    }
    if let Some(scene) = &options.scene {
        editor.state.open(scene.clone());
    }
    (editor, recovery)
}

fn layout_path(config: &std::path::Path) -> PathBuf {
    config.join("editor-layout.ron")
}

fn load_layout(config: &std::path::Path) -> Option<egui_dock::DockState<Tab>> {
    let text = std::fs::read_to_string(layout_path(config)).ok()?;
    match ron::from_str(&text) {
        Ok(layout) => Some(layout),
        Err(e) => {
            tracing::warn!("{}: ignoring the saved layout: {e}", layout_path(config).display());
            None
        }
    }
}

fn save_layout(config: &std::path::Path, dock: &egui_dock::DockState<Tab>) {
    if let Ok(text) = ron::to_string(dock) {
        if let Err(e) = files::write_atomic(&layout_path(config), text.as_bytes()) {
            tracing::warn!("{}: cannot save the layout: {e}", layout_path(config).display());
        }
    }
}

/// Device-side state. Field order is drop order: the renderer before the swapchain, the
/// swapchain (and its surface) before the window.
struct Gpu {
    /// The offscreen image the graph renders the scene into; the UI pass samples it.
    viewport: Option<HeadlessTarget>,
    /// The shadow-map panel's images, as egui textures (uploaded by the frame's UI upload pass).
    previews: Vec<egui::TextureHandle>,
    /// Which captures and range the previews show.
    previews_of: Option<(u64, Option<(f32, f32)>)>,
    renderer: Renderer,
    swapchain: Swapchain,
    device: Arc<Device>,
    window: Arc<Window>,
    generation: (u64, u64),
}

impl Drop for Gpu {
    fn drop(&mut self) {
        // Frames in flight finish before the images they use go.
        let _ = self.device.wait_idle();
    }
}

struct Host {
    options: EditOptions,
    editor: Editor,
    ctx: egui::Context,
    egui_state: Option<egui_winit::State>,
    gpu: Option<Gpu>,
    error: Option<EditError>,
    messages: Option<Arc<MessageLog>>,
    profiler: Profiler,
    frames: u32,
    last: Option<Instant>,
    trace_frames: u32,
    trace_path: Option<PathBuf>,
    /// Each stage's milliseconds in every timed frame (`coal bench editor`).
    stage_samples: Vec<(String, Vec<f64>)>,
    bench_frames: u32,
    title: String,
    /// Calls of `frame`, failed ones included (what the test hooks count).
    attempts: u64,
    /// Frames failed in a row.
    failures: u32,
    /// A swapchain image is acquired and not yet presented: a failure now cannot be survived
    /// (the acquire semaphore is signalled with nothing to wait on it).
    presenting: bool,
    /// Where the open scene goes if the editor has to stop (the recovery file).
    recovery: PathBuf,
    /// The `--exercise` script's window changes.
    exercise: Exercise,
    /// Frames presented (loading ones included) and frames skipped with no window area: the
    /// frame count `--exercise` steps are at.
    presented: u32,
    skipped: u32,
    /// The swapchain's (rebuilds, surface reports), kept for the report after it is gone.
    swapchain: (u32, u32),
    /// When the next frame is drawn (an idle editor draws none).
    redraw: Redraw,
    /// egui's wish for the next frame after the last one (`Duration::MAX`: none).
    egui_delay: Duration,
    /// The shadow-map panel's and the graph panel's refreshes (each draws a second time).
    shadow_refresh: Throttle,
    graph_refresh: Throttle,
    /// With `bench_idle`: the idle measurement once the timed frames are done.
    idle: Option<IdleBench>,
    /// Live reload's watcher (none until the window is up, or if it could not start).
    watch: Option<crate::live_reload::FileWatch>,
    /// What the watcher's interest was made from: (scene generation, assets version, file).
    watched: Option<(u64, u64, Option<PathBuf>)>,
    /// Wakes the event loop from the watcher's thread.
    proxy: Option<EventLoopProxy<FilesChanged>>,
}

/// The user event of the editor's event loop: the file watcher has changes ready.
#[derive(Clone, Copy, Debug)]
pub(crate) struct FilesChanged;

impl Host {
    fn create(&mut self, event_loop: &ActiveEventLoop) -> Result<(), EditError> {
        let (w, h) = self.options.size;
        let attributes =
            Window::default_attributes().with_title("Coal").with_inner_size(PhysicalSize::new(w, h));
        let window = Arc::new(
            event_loop
                .create_window(attributes)
                .map_err(|e| EditError::Window(format!("coal edit: cannot create a window: {e}")))?,
        );
        // SAFETY: the window outlives the surface (dropped after the swapchain in `Gpu`).
        let WindowDevice { device, surface, messages } =
            unsafe { create_window_device(window.as_ref(), self.options.validation)? };
        // Only a validated run reports (and is judged by) its messages.
        self.messages = device.instance.validation_enabled().then_some(messages);
        let shaders = match &self.options.shader_dir {
            Some(dir) => coal_vk::ShaderLibrary::from_dir_or_builtin(Some(dir))
                .map_err(|e| EditError::Io(format!("--shader-dir: {e}")))?,
            None => coal_vk::ShaderLibrary::builtin(),
        };
        let cache = coal_vk::pipelines::PipelineCache::new(
            &device,
            coal_vk::pipelines::PipelineCache::default_path(),
        )?;
        let mut renderer = Renderer::new(&device, shaders, cache)?;
        renderer.profiler = self.profiler.clone();
        renderer.upload_budget = Some(UPLOAD_BUDGET);
        let size = window.inner_size();
        let swapchain = Swapchain::new(
            &device,
            surface,
            SwapchainDesc { width: size.width, height: size.height, vsync: self.options.vsync },
            FRAMES_IN_FLIGHT,
        )?;
        let max_side = device.properties.limits.max_image_dimension2_d as usize;
        self.egui_state = Some(egui_winit::State::new(
            self.ctx.clone(),
            egui::ViewportId::ROOT,
            &window,
            Some(window.scale_factor() as f32),
            None,
            Some(max_side),
        ));
        self.editor.state.frame.device = device.name();
        self.gpu = Some(Gpu {
            viewport: None,
            previews: Vec::new(),
            previews_of: None,
            renderer,
            swapchain,
            device,
            window,
            generation: (u64::MAX, u64::MAX),
        });
        Ok(())
    }

    /// One editor frame: the UI (egui run and tessellation), the scene's update and upload,
    /// then one render graph that draws the scene into the viewport image and the UI over it
    /// onto the window, submitted once and presented.
    fn frame(&mut self) -> Result<(), EditError> {
        let screenshot = self.pending_screenshot();
        let Some(gpu) = self.gpu.as_mut() else { return Ok(()) };
        let size = gpu.window.inner_size();
        if size.width == 0 || size.height == 0 {
            std::thread::sleep(std::time::Duration::from_millis(16));
            return Ok(());
        }
        if let Some(change) = self.exercise.at_frame_start(self.presented + self.skipped) {
            change.apply(&mut gpu.swapchain, |size| request_size(&gpu.window, size));
        }
        let start = Instant::now();
        let dt = self.last.map_or(1.0 / 60.0, |t| (start - t).as_secs_f32().min(0.25));
        self.last = Some(start);
        self.profiler.frame_marker(u64::from(self.frames));
        let mut stages = Stages::default();

        let t = Instant::now();
        let slot = gpu.renderer.begin_frame()?;
        // The slot's previous frame has finished: its UI passes' GPU time is known.
        let ui_gpu_ms = (gpu.renderer.gpu_times().iter())
            .filter(|(name, _)| name == "ui" || name == "ui uploads")
            .map(|(_, ms)| *ms)
            .reduce(|a, b| a + b);
        stages.mark("wait for frame slot", t);
        self.attempts += 1;
        coal_vk::test_hooks::fail_at("COAL_TEST_FAIL_FRAME", self.attempts)?;
        coal_vk::test_hooks::panic_at("COAL_TEST_PANIC", self.attempts);
        self.apply_startup_selection();
        let want = self.editor.state.viewport_size;
        let Some(gpu) = self.gpu.as_mut() else { return Ok(()) };
        if gpu.viewport.as_ref().is_none_or(|v| viewport_size(v) != want) {
            // The old image is destroyed once the frames in flight that sample it finish.
            let [w, h] = [want[0].clamp(1, 8192), want[1].clamp(1, 8192)];
            gpu.viewport = Some(HeadlessTarget::srgb(&gpu.device, w, h)?);
        }
        self.editor.state.viewport_texture = Some(crate::ui_frame::VIEWPORT_TEXTURE);

        let output = self.run_ui(&mut stages)?;
        let scene = self.update_scene(dt, &mut stages)?;
        self.update_watch();
        self.shadow_previews(&scene)?;
        let t = Instant::now();
        let ui = {
            let _span = self.profiler.span("egui tessellate");
            let primitives = self.ctx.tessellate(output.shapes, output.pixels_per_point);
            crate::ui_frame::ui_frame(&primitives, output.pixels_per_point)
        };
        stages.mark("ui: tessellate", t);
        let Some(gpu) = self.gpu.as_mut() else { return Ok(()) };
        // Merged with the texture changes handed over above: kept until a frame draws them.
        gpu.renderer.set_ui(ui);
        let t = Instant::now();
        let acquired = gpu.swapchain.acquire(slot)?;
        self.presenting = acquired.is_some();
        let Some(image) = acquired else {
            self.skipped += 1;
            return Ok(());
        };
        if screenshot.is_some() {
            gpu.renderer.request_screenshot();
        }
        self.render(&scene, &image)?;
        if let Some(gpu) = self.gpu.as_ref() {
            self.editor.state.frame.uploads_pending = gpu.renderer.stats().pending;
        }
        stages.mark("render graph (plan, record, submit: scene and UI)", t);
        self.present(image, &mut stages)?;
        if let (Some(path), Some(gpu)) = (screenshot, self.gpu.as_mut()) {
            if let Some(shot) = gpu.renderer.take_screenshot()? {
                crate::report::save_screenshot(&path, &shot)?;
                let text = format!("Screenshot saved to {}", path.display());
                self.editor.state.console.push(Level::Info, text, None);
            }
        }
        self.finish_frame(start, stages, ui_gpu_ms);
        Ok(())
    }

    /// `--select`'s entity once the scene has loaded, and with `--bench` the first drawing
    /// entity (the benchmark measures the editor as used: something selected, its gizmo drawn).
    fn apply_startup_selection(&mut self) {
        let loaded = !self.editor.state.is_loading();
        if let Some(name) = self.options.select.take_if(|_| loaded) {
            if !self.editor.state.select_by_name(&name) {
                self.editor.state.console.push(
                    Level::Warn,
                    format!("--select: no entity named {name}"),
                    None,
                );
            }
        }
        if self.options.bench && self.editor.state.doc.selection.is_empty() && loaded {
            let world = &self.editor.state.doc.scene.world;
            let first =
                world.query::<&coal_engine::scene::Render>().iter().map(|(e, _)| e).min_by_key(|e| e.id());
            self.editor.state.doc.selection.set(first);
        }
    }

    /// Runs egui over the editor's panels; its shapes and texture changes are the UI pass's.
    fn run_ui(&mut self, stages: &mut Stages) -> Result<egui::FullOutput, EditError> {
        let (Some(gpu), Some(egui_state)) = (self.gpu.as_ref(), self.egui_state.as_mut()) else {
            return Err(EditError::Window("the window is gone".into()));
        };
        let requests = &mut self.editor.state.requests;
        if let Some(i) = requests.iter().position(|r| *r == Request::Paste) {
            requests.remove(i);
            match egui_state.clipboard_text() {
                Some(text) => self.editor.state.paste(&text, None),
                None => self.editor.state.console.push(
                    Level::Warn,
                    "Paste: the clipboard holds no text".into(),
                    None,
                ),
            }
        }
        let t = Instant::now();
        let input = egui_state.take_egui_input(&gpu.window);
        let mut output = {
            let _span = self.profiler.span("egui run");
            let editor = &mut self.editor;
            self.ctx.run_ui(input, |ui| editor.ui(ui))
        };
        egui_state.handle_platform_output(&gpu.window, std::mem::take(&mut output.platform_output));
        self.egui_delay =
            output.viewport_output.get(&egui::ViewportId::ROOT).map_or(Duration::MAX, |v| v.repaint_delay);
        let textures = crate::ui_frame::texture_changes(&mut output.textures_delta);
        stages.mark("ui: egui run", t);
        let Some(gpu) = self.gpu.as_mut() else { return Err(EditError::Window("the window is gone".into())) };
        gpu.renderer.set_ui(textures);
        let title = self.editor.state.title();
        if title != self.title {
            gpu.window.set_title(&title);
            self.title = title;
        }
        Ok(output)
    }

    /// Play mode's update, the upload of what the scene changed, and the frame scene to draw.
    fn update_scene(
        &mut self,
        dt: f32,
        stages: &mut Stages,
    ) -> Result<coal_engine::frame::FrameScene, EditError> {
        let t = Instant::now();
        self.editor.state.update(dt);
        if coal_vk::test_hooks::flag("COAL_TEST_SAVE_LOOP") && !self.editor.state.is_loading() {
            self.editor.state.save_and_autosave_in_a_loop();
        }
        let Some(gpu) = self.gpu.as_mut() else { return Err(EditError::Window("the window is gone".into())) };
        let generation = (self.editor.state.scene_generation, self.editor.state.doc.assets_version);
        if generation != gpu.generation {
            gpu.renderer.upload(&self.editor.state.doc.scene.assets)?;
            gpu.generation = generation;
        }
        gpu.renderer.settings = self.editor.state.settings.clone();
        let [w, h] = gpu.viewport.as_ref().map_or([1, 1], viewport_size);
        let scene = self.editor.state.frame_scene(w as f32 / h.max(1) as f32);
        stages.mark("update", t);
        Ok(scene)
    }

    /// The shadow-map panel's images: copied out by a frame every half second or so while the
    /// panel is on screen, read when that frame has finished, and shown as egui textures.
    fn shadow_previews(&mut self, scene: &coal_engine::frame::FrameScene) -> Result<(), EditError> {
        let Some(gpu) = self.gpu.as_mut() else { return Ok(()) };
        let state = &mut self.editor.state;
        if let Some(maps) = gpu.renderer.take_shadow_maps() {
            state.frame.shadow_maps = maps.iter().map(|m| crate::report::capture(m, scene)).collect();
            state.frame.shadow_generation += 1;
            // This frame's UI was laid out before the copies arrived: draw them in the next.
            self.redraw.event();
        }
        if state.shadows.wanted {
            match self.shadow_refresh.take(Instant::now()) {
                Ok(()) => {
                    gpu.renderer.capture_shadow_maps();
                    // The copies are read back when this frame's slot comes round again.
                    self.redraw.event();
                }
                Err(later) => later.into_iter().for_each(|t| self.redraw.at(t)),
            }
        }
        let shown = (state.frame.shadow_generation, state.shadows.range);
        if gpu.previews_of != Some(shown) {
            let options = egui::TextureOptions::NEAREST;
            let images =
                state.frame.shadow_maps.iter().map(|m| crate::ui::shadow_image(m, state.shadows.range));
            let mut previews = std::mem::take(&mut gpu.previews).into_iter();
            gpu.previews = images
                .enumerate()
                .map(|(i, image)| match previews.next() {
                    Some(mut handle) => {
                        handle.set(image, options);
                        handle
                    }
                    None => self.ctx.load_texture(format!("shadow map preview {i}"), image, options),
                })
                .collect();
            gpu.previews_of = Some(shown);
        }
        state.frame.shadow_textures = gpu.previews.iter().map(|p| p.id()).collect();
        state.shadows.wanted = false;
        Ok(())
    }

    /// Plans, records and submits the frame's one graph: the scene into the viewport image, the
    /// UI's uploads and the UI pass onto the acquired window image.
    fn render(
        &mut self,
        scene: &coal_engine::frame::FrameScene,
        image: &AcquiredImage,
    ) -> Result<(), EditError> {
        let Some(gpu) = self.gpu.as_mut() else { return Ok(()) };
        let Some(viewport) = gpu.viewport.as_mut() else {
            return Err(EditError::Window("the viewport image was not created".into()));
        };
        let target = FrameTarget {
            color: viewport.target(),
            before: viewport.access,
            after: ImageAccess::SampledFragment,
            wait: Some(image.acquired),
            signal: Some(image.rendered),
            window: Some(image.target),
        };
        let plan = {
            let _span = self.profiler.span("plan");
            gpu.renderer.plan(scene, &target)?
        };
        gpu.renderer.execute(scene, &plan, &target)?;
        viewport.access = ImageAccess::SampledFragment;
        crate::report::fill_frame_info(&mut self.editor.state.frame, &plan, &gpu.renderer);
        if std::mem::take(&mut self.editor.state.graph_wanted) {
            match self.graph_refresh.take(Instant::now()) {
                Ok(()) => {
                    self.editor.state.frame.omitted = omitted_passes(&mut gpu.renderer, scene, &target, &plan)
                }
                Err(later) => later.into_iter().for_each(|t| self.redraw.at(t)),
            }
        }
        Ok(())
    }

    /// Presents the window image (after an `--exercise` resize due now).
    fn present(&mut self, image: AcquiredImage, stages: &mut Stages) -> Result<(), EditError> {
        let Some(gpu) = self.gpu.as_mut() else { return Ok(()) };
        if let Some(size) = self.exercise.before_present(self.presented + self.skipped) {
            resize_before_present(&gpu.swapchain, size, |size| request_size(&gpu.window, Some(size)))?;
        }
        let t = Instant::now();
        {
            let _span = self.profiler.span("present");
            let presented = gpu.swapchain.present(&image);
            self.presenting = false;
            presented?;
        }
        self.presented += 1;
        self.swapchain = (gpu.swapchain.recreations(), gpu.swapchain.surface_reports());
        stages.mark("present", t);
        Ok(())
    }

    /// The frame's timings into the profiler panel and `--bench`'s samples; the trace and the
    /// report.
    fn finish_frame(&mut self, start: Instant, stages: Stages, ui_gpu_ms: Option<f64>) {
        let mut stages = stages.0;
        let total = start.elapsed().as_secs_f64() * 1e3;
        let info = &mut self.editor.state.frame;
        info.frame_ms.push_back(total as f32);
        while info.frame_ms.len() > 240 {
            info.frame_ms.pop_front();
        }
        if let Some(ms) = ui_gpu_ms {
            // The UI passes of this slot's previous frame, which has just finished on the device.
            stages.push(("ui: passes on the GPU".into(), ms));
        }
        info.cpu_ms = stages.clone();
        if self.loading() {
            return;
        }
        self.frames += 1;
        if self.options.bench && self.frames > BENCH_WARM_UP {
            self.bench_frames += 1;
            stages.push(("frame".into(), total));
            for (name, ms) in stages {
                match self.stage_samples.iter_mut().find(|(n, _)| *n == name) {
                    Some((_, samples)) => samples.push(ms),
                    None => self.stage_samples.push((name, vec![ms])),
                }
            }
        }
        if self.trace_frames > 0 {
            self.trace_frames -= 1;
            if self.trace_frames == 0 {
                self.finish_trace();
            }
        }
    }

    /// The `--report` file after a frame, saying whether the editor is now idle (no frame due,
    /// none scheduled): what tests driving the window wait on.
    fn write_report(&self) {
        if self.loading() {
            return;
        }
        if let (Some(path), Some(gpu)) = (&self.options.report, self.gpu.as_ref()) {
            let idle =
                !self.redraw.due(Instant::now(), self.continuous()) && self.redraw.deadline().is_none();
            let counts = gpu.device.resource_counts();
            let facts = crate::report::HostFacts {
                window: gpu.window.inner_size(),
                frames: self.frames,
                counts: Some(counts),
                idle,
            };
            crate::report::write_report(path, &self.editor, &facts);
        }
    }

    /// The screenshot this frame must take: F12's, or `--screenshot` on the last frame.
    fn pending_screenshot(&mut self) -> Option<PathBuf> {
        let mut shot = None;
        let requests = std::mem::take(&mut self.editor.state.requests);
        for r in requests {
            match r {
                Request::Screenshot(p) => shot = Some(p),
                Request::RecordTrace(p) => {
                    if self.options.trace.is_none() {
                        self.profiler.start();
                    }
                    self.trace_frames = 60;
                    self.trace_path = Some(p);
                    self.editor.state.frame.tracing = true;
                }
                other => self.editor.state.requests.push(other),
            }
        }
        let last = self.options.frames.is_some_and(|n| self.frames + 1 >= n) && !self.loading();
        if last {
            if let Some(p) = &self.options.screenshot {
                shot = Some(p.clone());
            }
        }
        shot
    }
}

/// Milliseconds of each stage of a frame, in order.
#[derive(Default)]
struct Stages(Vec<(String, f64)>);

impl Stages {
    fn mark(&mut self, name: &str, since: Instant) {
        self.0.push((name.to_string(), since.elapsed().as_secs_f64() * 1e3));
    }
}

/// The viewport image's size.
fn viewport_size(target: &HeadlessTarget) -> [u32; 2] {
    let e = target.target().extent;
    [e.width, e.height]
}

/// What this scene does not need: the passes a plan with every pass forced has beyond this
/// frame's (the planner leaves them out rather than declaring them), with the reason.
fn omitted_passes(
    renderer: &mut Renderer,
    scene: &coal_engine::frame::FrameScene,
    target: &FrameTarget,
    plan: &coal_engine::plan::FramePlan,
) -> Vec<(String, String)> {
    let mut forced = renderer.settings.clone();
    forced.force_passes = true;
    let kept = std::mem::replace(&mut renderer.settings, forced);
    let all = renderer.plan(scene, target);
    renderer.settings = kept;
    let Ok(all) = all else { return Vec::new() };
    let names: Vec<&str> = plan.graph.passes.iter().map(|p| p.name.as_str()).collect();
    (all.graph.passes.iter())
        .filter(|p| !names.contains(&p.name.as_str()))
        .map(|p| (p.name.clone(), p.kind.def().omitted.to_string()))
        .collect()
}

impl Host {
    /// Whether a scene or model is loading, or textures are on their way to the device: the
    /// frames meanwhile are not counted (`--frames`), timed or reported.
    fn loading(&self) -> bool {
        self.editor.state.is_loading() || !self.editor.state.frame.uploads_pending.is_empty()
    }

    /// Whether something runs that needs every frame: a `--frames` run (timed frames included,
    /// until the idle measurement), play mode, a scene or model loading or its textures
    /// uploading, a trace being recorded, frames failing, a window-change script, or a request
    /// waiting for a frame.
    fn continuous(&self) -> bool {
        let s = &self.editor.state;
        (self.options.frames.is_some() && self.idle.is_none())
            || s.play == PlayState::Playing
            || self.loading()
            || self.trace_frames > 0
            || self.failures > 0
            || !self.options.exercise.0.is_empty()
            || !s.requests.is_empty()
    }

    /// Something the window shows may have changed: draw, and let the panels refresh.
    fn changed(&mut self) {
        self.redraw.event();
        self.shadow_refresh.change();
        self.graph_refresh.change();
    }

    /// After `--bench`'s timed frames, begins the idle measurement if one is asked for (it
    /// starts once nothing is left to draw); false when the editor is done.
    fn start_idle_bench(&mut self) -> bool {
        match (self.options.bench, self.options.bench_idle, &self.idle) {
            (true, Some(length), None) => {
                self.idle = Some(IdleBench::Settling(length));
                true
            }
            (_, _, Some(idle)) => idle.figure().is_none(),
            _ => false,
        }
    }

    fn finish_trace(&mut self) {
        self.editor.state.frame.tracing = false;
        let Some(path) = self.trace_path.take() else { return };
        if self.options.trace.is_none() {
            self.profiler.stop();
        }
        match self.profiler.write_chrome_trace(&path) {
            Ok(()) => self.editor.state.console.push(
                Level::Info,
                format!("Trace written to {}", path.display()),
                None,
            ),
            Err(e) => self.editor.state.console.push(Level::Error, format!("{}: {e}", path.display()), None),
        }
    }
}

impl Host {
    /// Reports a failed frame in the console and goes on when the device is still usable;
    /// otherwise writes the scene to the recovery file, keeps the error and returns false.
    fn survive(&mut self, e: EditError) -> bool {
        self.failures += 1;
        if e.recoverable() && !self.presenting && self.failures <= MAX_FAILED_FRAMES {
            tracing::error!("frame failed: {e} (the editor goes on)");
            self.editor.state.console.push(Level::Error, format!("Frame failed: {e}"), None);
            if let Some(gpu) = &self.gpu {
                // Whatever the failed frame submitted finishes before the next one reuses its slot.
                let _ = gpu.device.wait_idle();
            }
            return true;
        }
        // Play mode's changes are not edits: what is saved is the scene as it was at Play.
        self.editor.state.stop();
        let doc = &self.editor.state.doc;
        if self.editor.state.unsaved() {
            match files::write_recovery(&self.recovery, doc, &self.editor.state.settings) {
                Ok(()) => eprintln!("coal edit: the open scene was saved to {}", self.recovery.display()),
                Err(w) => eprintln!("coal edit: could not save the open scene to the recovery file: {w}"),
            }
        }
        self.error = Some(e);
        false
    }
}

/// Asks the window system for an `--exercise` size (`None`: minimise).
fn request_size(window: &Window, size: Option<(u32, u32)>) {
    window.set_minimized(size.is_none());
    if let Some((w, h)) = size {
        let _ = window.request_inner_size(PhysicalSize::new(w, h));
    }
}

/// The text of a caught panic's payload.
fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic with no message".into())
}

impl ApplicationHandler<FilesChanged> for Host {
    fn user_event(&mut self, _event_loop: &ActiveEventLoop, _event: FilesChanged) {
        self.files_changed();
    }

    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.gpu.is_some() {
            return;
        }
        if let Err(e) = self.create(event_loop) {
            self.error = Some(e);
            event_loop.exit();
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        if let (Some(state), Some(gpu)) = (self.egui_state.as_mut(), self.gpu.as_ref()) {
            // egui asks to repaint on a redraw request too: that one is the frame itself.
            let repaint = state.on_window_event(&gpu.window, &event).repaint;
            if repaint && !matches!(event, WindowEvent::RedrawRequested) {
                self.changed();
            }
        }
        match event {
            WindowEvent::CloseRequested => self.editor.state.request_quit(),
            WindowEvent::Resized(size) => {
                self.changed();
                if let Some(gpu) = &mut self.gpu {
                    if !self.exercise.withholds_resize((size.width, size.height)) {
                        gpu.swapchain.resize(size.width, size.height);
                    }
                }
            }
            WindowEvent::RedrawRequested => {
                // A panic anywhere in a frame (the UI, an edit, the renderer) must not lose the
                // scene: it is caught here, the scene goes to the recovery file, and the editor
                // stops with the panic's message.
                let frame = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| self.frame()));
                let failed = match frame {
                    Ok(Ok(())) => {
                        self.failures = 0;
                        None
                    }
                    Ok(Err(e)) => Some(e),
                    Err(panic) => Some(EditError::Panic(panic_message(panic.as_ref()))),
                };
                if let Some(e) = failed {
                    if !self.survive(e) {
                        event_loop.exit();
                        return;
                    }
                }
                self.redraw.drawn(Instant::now(), self.egui_delay);
                self.write_report();
                if self.options.frames.is_some_and(|n| self.frames >= n) && !self.start_idle_bench() {
                    event_loop.exit();
                }
            }
            _ => {}
        }
        if self.editor.state.requests.contains(&Request::Quit) {
            event_loop.exit();
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        let now = Instant::now();
        let continuous = self.continuous();
        if continuous {
            self.changed();
        }
        if let Some(autosave) = self.editor.state.autosave_due() {
            self.redraw.at(autosave);
        }
        let due = self.redraw.due(now, continuous);
        if let Some(idle) = self.idle.as_mut() {
            if idle.step(now, due, self.frames) {
                event_loop.exit();
                return;
            }
            idle.end().into_iter().for_each(|t| self.redraw.at(t));
        }
        let Some(gpu) = &self.gpu else { return };
        if self.redraw.due(now, continuous) {
            event_loop.set_control_flow(ControlFlow::Poll);
            gpu.window.request_redraw();
        } else {
            event_loop.set_control_flow(match self.redraw.deadline() {
                Some(t) => ControlFlow::WaitUntil(t),
                None => ControlFlow::Wait,
            });
        }
    }

    fn exiting(&mut self, _event_loop: &ActiveEventLoop) {
        if let Some(gpu) = &self.gpu {
            let _ = gpu.device.wait_idle();
        }
        self.gpu = None;
    }
}
