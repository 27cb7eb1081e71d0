//! The editor window: winit and a swapchain; each frame the render graph draws the scene into
//! the viewport image, then the UI pass (egui through egui-ash-renderer) draws the panels onto
//! the swapchain image, sampling the viewport image as a texture.
//!
//! Both go to the one graphics queue in order: the graph's submission ends with the viewport
//! image transitioned for fragment-shader sampling (its "ui" pass), and the UI submission,
//! which waits on the swapchain's acquire semaphore, comes after it.

use crate::console::Level;
use crate::document::Document;
use crate::files;
use crate::ui::{Editor, FrameInfo, PassRow, Request, ShadowCapture, Tab};
use ash::vk;
use coal_engine::profile::Profiler;
use coal_engine::settings::RenderSettings;
use coal_vk::context::{Device, MessageLog, Validation};
use coal_vk::readback::whole_image_region;
use coal_vk::renderer::{FrameTarget, Renderer, FRAMES_IN_FLIGHT};
use coal_vk::resources::{Buffer, BufferDesc, Sampler, SamplerDesc};
use coal_vk::sync::{image_barrier_raw, ImageAccess};
use coal_vk::targets::{
    create_window_device, resize_before_present, Exercise, ExerciseScript, HeadlessTarget, Swapchain,
    SwapchainDesc, WindowDevice, COLOR_RANGE,
};
use coal_vk::VkError;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::window::{Window, WindowId};

/// Frames `coal bench editor` leaves out at the start: egui adds glyphs to its font atlas in the
/// first frames (each update waits for the queue to drain), and the shadow-map previews start.
pub const BENCH_WARM_UP: u32 = 30;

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
            EditError::Vulkan(VkError::Call { result, .. }) => *result != vk::Result::ERROR_DEVICE_LOST,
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
    let event_loop = EventLoop::new()
        .map_err(|e| EditError::Window(format!("coal edit: cannot open the display ({e})")))?;
    let mut editor = Editor::new(Document::new(Default::default(), None), options.settings.clone());
    editor.state.recent = files::Recent::load(config.join("recent.txt"));
    // Autosaves go to the data folder (the config folder too when a test gives one).
    let data = options.config_dir.clone().unwrap_or_else(files::data_dir);
    let recovery = data.join("recovery.scene.ron");
    if recovery.exists() {
        editor.state.offer_recovery(recovery.clone());
    }
    editor.state.recovery_path = Some(recovery.clone());
    if let Some(layout) = load_layout(&config) {
        editor.dock = layout;
    }
    // Every panel the layout lost (an older layout file) comes back.
    for tab in Tab::ALL {
        editor.open_tab(tab);
    }
    if let Some(scene) = &options.scene {
        editor.state.open(scene.clone());
    }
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
    };
    app.ctx.set_visuals(egui::Visuals::dark());
    event_loop
        .run_app(&mut app)
        .map_err(|e| EditError::Window(format!("coal edit: event loop failed: {e}")))?;
    app.gpu = None;
    save_layout(&config, &app.editor.dock);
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

/// The offscreen image the graph renders into and the descriptor set the UI samples it with.
struct ViewportImage {
    target: HeadlessTarget,
    set: vk::DescriptorSet,
    texture: egui::TextureId,
    access: ImageAccess,
    size: [u32; 2],
}

/// One shadow-map preview image and the set egui samples it through.
struct Preview {
    image: coal_vk::resources::Image,
    set: vk::DescriptorSet,
    texture: egui::TextureId,
    access: ImageAccess,
}

/// Device-side state. Field order is drop order: everything before the swapchain, the swapchain
/// (and its surface) before the window.
struct Gpu {
    egui: egui_ash_renderer::Renderer<egui_ash_renderer::allocator::DefaultAllocator>,
    viewport: Option<ViewportImage>,
    /// The shadow-map panel's images, uploaded by the UI pass (egui's own uploads wait for the
    /// whole queue to drain).
    previews: Vec<Preview>,
    /// Which captures and range the previews show.
    previews_of: Option<(u64, Option<(f32, f32)>)>,
    /// Staging buffers of this frame's preview uploads, dropped (retired) after its submission.
    staging: Vec<(Buffer, usize)>,
    /// Previews replaced this frame: the UI built this frame may still draw them, so their
    /// texture ids stay registered until its UI pass has been submitted (see [`retire_previews`]).
    replaced: Vec<Preview>,
    sampler: Sampler,
    set_layout: vk::DescriptorSetLayout,
    set_pool: vk::DescriptorPool,
    cmd_pool: vk::CommandPool,
    upload_pool: vk::CommandPool,
    cmds: Vec<vk::CommandBuffer>,
    submitted: Vec<u64>,
    /// Two timestamps per frame slot around the UI pass.
    queries: vk::QueryPool,
    timed: Vec<bool>,
    pending_free: Vec<(u64, Vec<egui::TextureId>)>,
    /// egui's textures the UI renderer holds.
    uploaded: std::collections::HashSet<egui::TextureId>,
    swapchain: Swapchain,
    renderer: Renderer,
    device: Arc<Device>,
    window: Arc<Window>,
    generation: (u64, u64),
}

impl Drop for Gpu {
    fn drop(&mut self) {
        let _ = self.device.wait_idle();
        let raw = &self.device.raw;
        // SAFETY: the device is idle; these objects are ours and used by nothing else.
        unsafe {
            raw.destroy_query_pool(self.queries, None);
            raw.destroy_command_pool(self.cmd_pool, None);
            raw.destroy_command_pool(self.upload_pool, None);
            raw.destroy_descriptor_pool(self.set_pool, None);
            raw.destroy_descriptor_set_layout(self.set_layout, None);
        }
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
}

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
        let mut renderer = Renderer::with_default_caches(&device)?;
        renderer.profiler = self.profiler.clone();
        let size = window.inner_size();
        let swapchain = Swapchain::new(
            &device,
            surface,
            SwapchainDesc { width: size.width, height: size.height, vsync: self.options.vsync },
            FRAMES_IN_FLIGHT,
        )?;
        let format = swapchain.format();
        let srgb = matches!(format, vk::Format::B8G8R8A8_SRGB | vk::Format::R8G8B8A8_SRGB);
        let egui = egui_ash_renderer::Renderer::with_default_allocator(
            &device.instance.raw,
            device.physical,
            device.raw.clone(),
            egui_ash_renderer::RenderMode::DynamicRendering(egui_ash_renderer::DynamicRendering {
                color_attachment_format: format,
                depth_attachment_format: None,
                stencil_attachment_format: None,
            }),
            egui_ash_renderer::Options {
                in_flight_frames: FRAMES_IN_FLIGHT,
                srgb_framebuffer: srgb,
                ..Default::default()
            },
        )
        .map_err(|e| EditError::Window(format!("coal edit: the UI renderer failed: {e}")))?;
        let raw = &device.raw;
        // The viewport's set uses the same layout as egui's textures (one combined sampler).
        let binding = [vk::DescriptorSetLayoutBinding::default()
            .binding(0)
            .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
            .descriptor_count(1)
            .stage_flags(vk::ShaderStageFlags::FRAGMENT)];
        let call = |c: &'static str| move |e| VkError::Call { call: c, result: e };
        // SAFETY: plain object creation on a live device.
        let (set_layout, set_pool, cmd_pool, upload_pool) = unsafe {
            let set_layout = raw
                .create_descriptor_set_layout(
                    &vk::DescriptorSetLayoutCreateInfo::default().bindings(&binding),
                    None,
                )
                .map_err(call("vkCreateDescriptorSetLayout"))?;
            let sizes = [vk::DescriptorPoolSize {
                ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
                descriptor_count: 8,
            }];
            let set_pool = raw
                .create_descriptor_pool(
                    &vk::DescriptorPoolCreateInfo::default()
                        .flags(vk::DescriptorPoolCreateFlags::FREE_DESCRIPTOR_SET)
                        .max_sets(32)
                        .pool_sizes(&sizes),
                    None,
                )
                .map_err(call("vkCreateDescriptorPool"))?;
            let pool_info = vk::CommandPoolCreateInfo::default()
                .queue_family_index(device.queue_family)
                .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
            let cmd_pool = raw.create_command_pool(&pool_info, None).map_err(call("vkCreateCommandPool"))?;
            let upload_pool =
                raw.create_command_pool(&pool_info, None).map_err(call("vkCreateCommandPool"))?;
            (set_layout, set_pool, cmd_pool, upload_pool)
        };
        // SAFETY: plain object creation.
        let queries = unsafe {
            raw.create_query_pool(
                &vk::QueryPoolCreateInfo::default()
                    .query_type(vk::QueryType::TIMESTAMP)
                    .query_count(2 * FRAMES_IN_FLIGHT as u32),
                None,
            )
        }
        .map_err(call("vkCreateQueryPool"))?;
        device.set_name(queries, "ui pass timestamps");
        device.set_name(cmd_pool, "ui pass command pool");
        device.set_name(upload_pool, "ui texture upload pool");
        let cmds = unsafe {
            raw.allocate_command_buffers(
                &vk::CommandBufferAllocateInfo::default()
                    .command_pool(cmd_pool)
                    .level(vk::CommandBufferLevel::PRIMARY)
                    .command_buffer_count(FRAMES_IN_FLIGHT as u32),
            )
        }
        .map_err(call("vkAllocateCommandBuffers"))?;
        for (i, c) in cmds.iter().enumerate() {
            device.set_name(*c, &format!("ui pass (slot {i})"));
        }
        let sampler = Sampler::new(&device, SamplerDesc::LINEAR_CLAMP, "viewport sampler")?;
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
            egui,
            viewport: None,
            previews: Vec::new(),
            previews_of: None,
            staging: Vec::new(),
            replaced: Vec::new(),
            sampler,
            set_layout,
            set_pool,
            cmd_pool,
            upload_pool,
            cmds,
            submitted: vec![0; FRAMES_IN_FLIGHT],
            queries,
            timed: vec![false; FRAMES_IN_FLIGHT],
            pending_free: Vec::new(),
            uploaded: Default::default(),
            swapchain,
            renderer,
            device,
            window,
            generation: (u64::MAX, u64::MAX),
        });
        Ok(())
    }

    fn frame(&mut self) -> Result<(), EditError> {
        let screenshot = self.pending_screenshot();
        let Some(gpu) = self.gpu.as_mut() else { return Ok(()) };
        let Some(egui_state) = self.egui_state.as_mut() else { return Ok(()) };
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
        let mut stages: Vec<(String, f64)> = Vec::new();
        let mark = |stages: &mut Vec<(String, f64)>, name: &str, since: Instant| {
            stages.push((name.to_string(), since.elapsed().as_secs_f64() * 1e3));
        };

        let t = Instant::now();
        let slot = gpu.renderer.begin_frame()?;
        gpu.device.wait_for(gpu.submitted[slot])?;
        let ui_gpu_ms = read_ui_time(gpu, slot);
        let completed = gpu.device.completed()?;
        let (done, waiting): (Vec<_>, Vec<_>) =
            std::mem::take(&mut gpu.pending_free).into_iter().partition(|(v, _)| *v <= completed);
        gpu.pending_free = waiting;
        for id in done.into_iter().flat_map(|(_, ids)| ids) {
            gpu.uploaded.remove(&id);
            gpu.egui.free_texture(id).map_err(|e| EditError::Window(format!("UI texture: {e}")))?;
        }
        mark(&mut stages, "wait for frame slot", t);
        self.attempts += 1;
        coal_vk::test_hooks::fail_at("COAL_TEST_FAIL_FRAME", self.attempts)?;
        coal_vk::test_hooks::panic_at("COAL_TEST_PANIC", self.attempts);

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
        if self.options.bench && self.editor.state.doc.selection.is_none() && loaded {
            // The benchmark measures the editor as used: something selected, its gizmo drawn.
            let world = &self.editor.state.doc.scene.world;
            let first =
                world.query::<&coal_engine::scene::Render>().iter().map(|(e, _)| e).min_by_key(|e| e.id());
            self.editor.state.doc.selection = first;
        }
        // The viewport follows the panel's size as laid out last frame.
        let want = self.editor.state.viewport_size;
        if gpu.viewport.as_ref().is_none_or(|v| v.size != want) {
            resize_viewport(gpu, want)?;
        }
        self.editor.state.viewport_texture = gpu.viewport.as_ref().map(|v| v.texture);

        // The UI: egui run and tessellation.
        let t = Instant::now();
        let input = egui_state.take_egui_input(&gpu.window);
        let mut output = {
            let _span = self.profiler.span("egui run");
            let editor = &mut self.editor;
            self.ctx.run_ui(input, |ui| editor.ui(ui))
        };
        egui_state.handle_platform_output(&gpu.window, output.platform_output);
        // Taken now so that no early return drops them unapplied.
        let texture_sets = std::mem::take(&mut output.textures_delta.set);
        let freed: Vec<egui::TextureId> =
            std::mem::take(&mut output.textures_delta.free).into_iter().collect();
        mark(&mut stages, "ui: egui run", t);
        let title = self.editor.state.title();
        if title != self.title {
            gpu.window.set_title(&title);
            self.title = title;
        }

        // The scene: update (play mode), upload what changed, render into the viewport.
        let t = Instant::now();
        self.editor.state.update(dt);
        if coal_vk::test_hooks::flag("COAL_TEST_SAVE_LOOP") && !self.editor.state.is_loading() {
            self.editor.state.save_and_autosave_in_a_loop();
        }
        let generation = (self.editor.state.scene_generation, self.editor.state.doc.assets_version);
        if generation != gpu.generation {
            gpu.renderer.upload(&self.editor.state.doc.scene.assets)?;
            gpu.generation = generation;
        }
        mark(&mut stages, "update", t);
        let t = Instant::now();
        let Some(viewport) = gpu.viewport.as_mut() else {
            return Err(EditError::Window("the viewport image was not created".into()));
        };
        gpu.renderer.settings = self.editor.state.settings.clone();
        let aspect = viewport.size[0] as f32 / viewport.size[1].max(1) as f32;
        let scene = self.editor.state.frame_scene(aspect);
        let target = FrameTarget {
            color: viewport.target.target(),
            before: viewport.access,
            after: ImageAccess::SampledFragment,
            wait: None,
            signal: None,
        };
        let plan = {
            let _span = self.profiler.span("plan");
            gpu.renderer.plan(&scene, &target)?
        };
        gpu.renderer.execute(&scene, &plan, &target)?;
        viewport.access = ImageAccess::SampledFragment;
        mark(&mut stages, "render graph (plan, record, submit)", t);
        fill_frame_info(&mut self.editor.state.frame, &plan, &gpu.renderer);
        if std::mem::take(&mut self.editor.state.graph_wanted) && self.frames % 30 == 0 {
            // What this scene does not need: the passes a plan with every pass forced has beyond
            // this frame's (the planner leaves them out rather than declaring them).
            let mut forced = gpu.renderer.settings.clone();
            forced.force_passes = true;
            let kept = std::mem::replace(&mut gpu.renderer.settings, forced);
            let all = gpu.renderer.plan(&scene, &target);
            gpu.renderer.settings = kept;
            if let Ok(all) = all {
                let names: Vec<String> = plan.graph.passes.iter().map(|p| p.name.clone()).collect();
                self.editor.state.frame.omitted = all
                    .graph
                    .passes
                    .iter()
                    .filter(|p| !names.contains(&p.name))
                    .map(|p| (p.name.clone(), omitted_reason(&p.kind).to_string()))
                    .collect();
            }
        }
        // The shadow-map panel's images: copied out by a frame every half second or so while the
        // panel is on screen, read when that frame has finished.
        if let Some(maps) = gpu.renderer.take_shadow_maps() {
            self.editor.state.frame.shadow_maps = maps.iter().map(|m| capture(m, &scene)).collect();
            self.editor.state.frame.shadow_generation += 1;
        }
        if self.editor.state.shadows.wanted && self.frames % 30 == 0 {
            gpu.renderer.capture_shadow_maps();
        }
        let shown = (self.editor.state.frame.shadow_generation, self.editor.state.shadows.range);
        if gpu.previews_of != Some(shown) && !self.editor.state.frame.shadow_maps.is_empty() {
            stage_previews(gpu, &self.editor.state.frame.shadow_maps, self.editor.state.shadows.range)?;
            gpu.previews_of = Some(shown);
        }
        self.editor.state.frame.shadow_textures = gpu.previews.iter().map(|p| p.texture).collect();
        self.editor.state.shadows.wanted = false;

        // UI textures (the font atlas, shadow-map images) and the UI pass.
        let t = Instant::now();
        if !texture_sets.is_empty() {
            // A new texture is a new image; an update rewrites (or replaces) one that frames in
            // flight may sample, so only then wait for them (the font atlas, now and then).
            if texture_sets.keys().any(|id| gpu.uploaded.contains(id)) {
                gpu.device.wait_idle()?;
            }
            gpu.uploaded.extend(texture_sets.keys().copied());
            let (egui, pool) = (&mut gpu.egui, gpu.upload_pool);
            for (id, deltas) in &texture_sets {
                for delta in deltas {
                    gpu.device
                        .with_queue(|queue| egui.set_texture(queue, pool, *id, delta))
                        .map_err(|e| EditError::Window(format!("UI texture upload: {e}")))?;
                }
            }
        }
        mark(&mut stages, "ui: texture uploads", t);
        let t = Instant::now();
        let primitives = {
            let _span = self.profiler.span("egui tessellate");
            self.ctx.tessellate(output.shapes, output.pixels_per_point)
        };
        mark(&mut stages, "ui: tessellate", t);
        let t = Instant::now();
        let acquired = gpu.swapchain.acquire(slot)?;
        self.presenting = acquired.is_some();
        let Some(image) = acquired else {
            gpu.pending_free.push((gpu.device.submitted(), freed));
            retire_previews(gpu);
            self.skipped += 1;
            return Ok(());
        };
        let cmd = gpu.cmds[slot];
        let extent = image.target.extent;
        let readback = match &screenshot {
            Some(_) => Some(Buffer::new(
                &gpu.device,
                BufferDesc::readback(u64::from(extent.width) * u64::from(extent.height) * 4)
                    .name("screenshot"),
            )?),
            None => None,
        };
        record_ui_pass(
            gpu,
            cmd,
            slot,
            &image.target,
            output.pixels_per_point,
            &primitives,
            readback.as_ref(),
        )?;
        let waits = [vk::SemaphoreSubmitInfo::default()
            .semaphore(image.acquired)
            .stage_mask(vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT)];
        let signals = [vk::SemaphoreSubmitInfo::default()
            .semaphore(image.rendered)
            .stage_mask(vk::PipelineStageFlags2::ALL_COMMANDS)];
        let value = {
            let _span = self.profiler.span("submit ui");
            gpu.device.submit(&[cmd], &waits, &signals, "ui")?
        };
        gpu.submitted[slot] = value;
        // Retired: freed once this submission has finished.
        gpu.staging.clear();
        gpu.pending_free.push((value, freed));
        retire_previews(gpu);
        mark(&mut stages, "ui: pass record + submit", t);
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
        mark(&mut stages, "present", t);
        if let (Some(path), Some(buffer)) = (screenshot, readback) {
            gpu.device.wait_for(value)?;
            save_screenshot(&path, extent, image.target.format, buffer.mapped())?;
            self.editor.state.console.push(
                Level::Info,
                format!("Screenshot saved to {}", path.display()),
                None,
            );
        }

        let window_size = gpu.window.inner_size();
        let total = start.elapsed().as_secs_f64() * 1e3;
        let info = &mut self.editor.state.frame;
        info.frame_ms.push_back(total as f32);
        while info.frame_ms.len() > 240 {
            info.frame_ms.pop_front();
        }
        if let Some(ms) = ui_gpu_ms {
            // The UI pass of this slot's previous frame, which has just finished on the device.
            stages.push(("ui: pass on the GPU".into(), ms));
            info.gpu_ms.push(("ui".into(), ms));
        }
        info.cpu_ms = stages.clone();
        if self.editor.state.is_loading() {
            return Ok(());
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
        if let Some(path) = &self.options.report {
            let counts = self.gpu.as_ref().map(|g| g.device.resource_counts());
            write_report(path, &self.editor, window_size, self.frames, counts);
        }
        Ok(())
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
        let last =
            self.options.frames.is_some_and(|n| self.frames + 1 >= n) && !self.editor.state.is_loading();
        if last {
            if let Some(p) = &self.options.screenshot {
                shot = Some(p.clone());
            }
        }
        shot
    }
}

impl Host {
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

/// Replaces the viewport image by one of `size` (the old one is retired with its set).
fn resize_viewport(gpu: &mut Gpu, size: [u32; 2]) -> Result<(), EditError> {
    let [w, h] = [size[0].clamp(1, 8192), size[1].clamp(1, 8192)];
    if let Some(old) = gpu.viewport.take() {
        gpu.egui.remove_user_texture(old.texture);
        retire_set(gpu, old.set);
        drop(old.target);
    }
    let target = HeadlessTarget::new(&gpu.device, w, h, vk::Format::R8G8B8A8_SRGB)?;
    let set = texture_set(gpu, target.target().view, &format!("viewport {w}x{h}"))?;
    let texture = gpu.egui.add_user_texture(set);
    gpu.viewport = Some(ViewportImage { target, set, texture, access: ImageAccess::Undefined, size: [w, h] });
    Ok(())
}

/// A set of the egui layout sampling `view`.
fn texture_set(gpu: &Gpu, view: vk::ImageView, name: &str) -> Result<vk::DescriptorSet, EditError> {
    let layouts = [gpu.set_layout];
    // SAFETY: the pool and layout are live.
    let set = unsafe {
        gpu.device.raw.allocate_descriptor_sets(
            &vk::DescriptorSetAllocateInfo::default().descriptor_pool(gpu.set_pool).set_layouts(&layouts),
        )
    }
    .map_err(|e| VkError::Call { call: "vkAllocateDescriptorSets", result: e })?[0];
    gpu.device.count_descriptor_sets(1);
    let image_info = [vk::DescriptorImageInfo::default()
        .sampler(gpu.sampler.raw)
        .image_view(view)
        .image_layout(vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL)];
    let write = [vk::WriteDescriptorSet::default()
        .dst_set(set)
        .dst_binding(0)
        .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
        .image_info(&image_info)];
    // SAFETY: the set is new and unused.
    unsafe { gpu.device.raw.update_descriptor_sets(&write, &[]) };
    gpu.device.set_name(set, name);
    Ok(set)
}

/// Frees a set once no submission can use it.
fn retire_set(gpu: &Gpu, set: vk::DescriptorSet) {
    let pool = gpu.set_pool;
    // SAFETY (in the closure): retired sets are freed once no submission can use them, on the
    // thread that owns the pool (the main thread collects garbage).
    gpu.device.retire(move |d| unsafe {
        let _ = d.raw.free_descriptor_sets(pool, &[set]);
        d.count_descriptor_sets(-1);
    });
}

/// Makes the preview images match `maps` (same sizes) and stages their texels for this
/// frame's UI pass.
fn stage_previews(gpu: &mut Gpu, maps: &[ShadowCapture], range: Option<(f32, f32)>) -> Result<(), EditError> {
    for (i, map) in maps.iter().enumerate() {
        let (w, h) = (map.width as u32, map.height as u32);
        let fits = gpu.previews.get(i).is_some_and(|p| p.image.desc.width == w && p.image.desc.height == h);
        if !fits {
            if i < gpu.previews.len() {
                let old = gpu.previews.remove(i);
                gpu.replaced.push(old);
            }
            let image = coal_vk::resources::Image::new(
                &gpu.device,
                coal_vk::resources::ImageDesc::texture(w, h, vk::Format::R8G8B8A8_SRGB, 1)
                    .name(format!("shadow map preview {i}")),
            )?;
            let set = texture_set(gpu, image.view, &format!("shadow map preview {i}"))?;
            let texture = gpu.egui.add_user_texture(set);
            gpu.previews.insert(i, Preview { image, set, texture, access: ImageAccess::Undefined });
        }
        let pixels: Vec<u8> =
            crate::ui::shadow_image(map, range).pixels.iter().flat_map(|c| c.to_array()).collect();
        let buffer = Buffer::with_data(
            &gpu.device,
            BufferDesc::upload(pixels.len() as u64, vk::BufferUsageFlags::TRANSFER_SRC)
                .name("shadow preview staging"),
            &pixels,
        )?;
        gpu.staging.push((buffer, i));
    }
    while gpu.previews.len() > maps.len() {
        if let Some(old) = gpu.previews.pop() {
            gpu.replaced.push(old);
        }
    }
    Ok(())
}

/// Unregisters the previews replaced this frame, once this frame's UI (which was built before
/// they were replaced and may draw them) has been recorded; their sets and images are retired,
/// so they are destroyed only when no submission in flight can sample them.
fn retire_previews(gpu: &mut Gpu) {
    for old in std::mem::take(&mut gpu.replaced) {
        gpu.egui.remove_user_texture(old.texture);
        retire_set(gpu, old.set);
    }
}

/// Records the UI pass onto the swapchain image (and, for a screenshot, a copy of it).
fn record_ui_pass(
    gpu: &mut Gpu,
    cmd: vk::CommandBuffer,
    slot: usize,
    target: &coal_vk::targets::ColorTarget,
    pixels_per_point: f32,
    primitives: &[egui::ClippedPrimitive],
    readback: Option<&Buffer>,
) -> Result<(), EditError> {
    let device = gpu.device.clone();
    let raw = &device.raw;
    let range = COLOR_RANGE;
    let call = |c: &'static str| move |e| VkError::Call { call: c, result: e };
    // SAFETY: the slot's previous submission finished, so the buffer can be reset and recorded.
    unsafe {
        raw.reset_command_buffer(cmd, vk::CommandBufferResetFlags::empty())
            .map_err(call("vkResetCommandBuffer"))?;
        raw.begin_command_buffer(
            cmd,
            &vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT),
        )
        .map_err(call("vkBeginCommandBuffer"))?;
    }
    device.begin_label(cmd, "ui");
    for (buffer, i) in &gpu.staging {
        let Some(preview) = gpu.previews.get_mut(*i) else { continue };
        let image = &preview.image;
        coal_vk::sync::image_barrier(&device, cmd, image, preview.access, ImageAccess::TransferDst);
        let region = whole_image_region(vk::ImageAspectFlags::COLOR, image.desc.width, image.desc.height);
        // SAFETY: the image is a transfer destination now; the buffer holds every texel.
        unsafe {
            raw.cmd_copy_buffer_to_image(
                cmd,
                buffer.raw,
                image.raw,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &[region],
            )
        };
        coal_vk::sync::image_barrier(
            &device,
            cmd,
            image,
            ImageAccess::TransferDst,
            ImageAccess::SampledFragment,
        );
        preview.access = ImageAccess::SampledFragment;
    }
    let q = 2 * slot as u32;
    // SAFETY: the slot's queries were read (or never written) after its last frame finished.
    unsafe {
        raw.cmd_reset_query_pool(cmd, gpu.queries, q, 2);
        raw.cmd_write_timestamp2(cmd, vk::PipelineStageFlags2::TOP_OF_PIPE, gpu.queries, q);
    }
    image_barrier_raw(&device, cmd, target.image, range, ImageAccess::Acquired, ImageAccess::ColorAttachment);
    let attachment = [vk::RenderingAttachmentInfo::default()
        .image_view(target.view)
        .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
        .load_op(vk::AttachmentLoadOp::CLEAR)
        .store_op(vk::AttachmentStoreOp::STORE)
        .clear_value(vk::ClearValue { color: vk::ClearColorValue { float32: [0.02, 0.02, 0.025, 1.0] } })];
    let info = vk::RenderingInfo::default()
        .render_area(vk::Rect2D { offset: vk::Offset2D::default(), extent: target.extent })
        .layer_count(1)
        .color_attachments(&attachment);
    // SAFETY: the image is in COLOR_ATTACHMENT_OPTIMAL (barrier above).
    unsafe { raw.cmd_begin_rendering(cmd, &info) };
    gpu.egui
        .cmd_draw(cmd, target.extent, pixels_per_point, primitives)
        .map_err(|e| EditError::Window(format!("UI pass: {e}")))?;
    // SAFETY: the rendering scope begun above.
    unsafe { raw.cmd_end_rendering(cmd) };
    match readback {
        Some(buffer) => {
            image_barrier_raw(
                &device,
                cmd,
                target.image,
                range,
                ImageAccess::ColorAttachment,
                ImageAccess::TransferSrc,
            );
            let region =
                whole_image_region(vk::ImageAspectFlags::COLOR, target.extent.width, target.extent.height);
            // SAFETY: the image is a transfer source now; the buffer holds every texel.
            unsafe {
                raw.cmd_copy_image_to_buffer(
                    cmd,
                    target.image,
                    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                    buffer.raw,
                    &[region],
                )
            };
            coal_vk::sync::host_read_barrier(
                &device,
                cmd,
                vk::PipelineStageFlags2::COPY,
                vk::AccessFlags2::TRANSFER_WRITE,
            );
            image_barrier_raw(
                &device,
                cmd,
                target.image,
                range,
                ImageAccess::TransferSrc,
                ImageAccess::Present,
            );
        }
        None => image_barrier_raw(
            &device,
            cmd,
            target.image,
            range,
            ImageAccess::ColorAttachment,
            ImageAccess::Present,
        ),
    }
    // SAFETY: query q + 1 was reset above.
    unsafe { raw.cmd_write_timestamp2(cmd, vk::PipelineStageFlags2::ALL_COMMANDS, gpu.queries, q + 1) };
    gpu.timed[slot] = true;
    device.end_label(cmd);
    // SAFETY: every scope opened above was closed.
    unsafe { raw.end_command_buffer(cmd) }.map_err(call("vkEndCommandBuffer"))?;
    Ok(())
}

/// Milliseconds the slot's last UI pass took on the device (it has finished).
fn read_ui_time(gpu: &mut Gpu, slot: usize) -> Option<f64> {
    if !std::mem::take(&mut gpu.timed[slot]) {
        return None;
    }
    let mut ticks = [0u64; 2];
    // SAFETY: the submission that wrote these queries has finished (waited for by the caller).
    unsafe {
        gpu.device.raw.get_query_pool_results(
            gpu.queries,
            2 * slot as u32,
            &mut ticks,
            vk::QueryResultFlags::TYPE_64,
        )
    }
    .ok()?;
    let period = f64::from(gpu.device.properties.limits.timestamp_period);
    Some(ticks[1].saturating_sub(ticks[0]) as f64 * period / 1e6)
}

fn save_screenshot(
    path: &std::path::Path,
    extent: vk::Extent2D,
    format: vk::Format,
    bytes: &[u8],
) -> Result<(), EditError> {
    let n = extent.width as usize * extent.height as usize * 4;
    let bgra = matches!(format, vk::Format::B8G8R8A8_SRGB | vk::Format::B8G8R8A8_UNORM);
    let rgba: Vec<u8> = bytes[..n]
        .chunks_exact(4)
        .flat_map(|c| if bgra { [c[2], c[1], c[0], 255] } else { [c[0], c[1], c[2], 255] })
        .collect();
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| EditError::Io(format!("{}: {e}", dir.display())))?;
    }
    image::save_buffer(path, &rgba, extent.width, extent.height, image::ExtendedColorType::Rgba8)
        .map_err(|e| EditError::Io(format!("{}: {e}", path.display())))
}

fn fill_frame_info(info: &mut FrameInfo, plan: &coal_engine::plan::FramePlan, renderer: &Renderer) {
    let graph = &plan.graph;
    let name = |id| graph.resource_name(id).unwrap_or("?").to_string();
    info.passes = graph
        .passes
        .iter()
        .zip(&plan.lists)
        .map(|(p, l)| PassRow {
            name: p.name.clone(),
            reads: p.reads.iter().map(|(r, a)| format!("{} ({a:?})", name(*r))).collect(),
            writes: p.writes.iter().map(|(r, a)| format!("{} ({a:?})", name(*r))).collect(),
            barriers: p.barriers.len(),
            draws: l.draws,
        })
        .collect();
    info.culled = graph.culled.iter().map(|c| (c.name.clone(), c.reason.clone())).collect();
    info.gpu_ms = renderer.gpu_times().to_vec();
}

/// Why the planner leaves a pass of `kind` out of a frame that does not force every pass.
fn omitted_reason(kind: &coal_engine::graph::PassKind) -> &'static str {
    use coal_engine::graph::PassKind;
    match kind {
        PassKind::Shadow { .. } => "no shadow caster in this map's (or cube face's) view",
        PassKind::Skybox => "the scene has no skybox (sky=auto)",
        PassKind::Transparent => "nothing transparent is drawn",
        PassKind::BloomBright | PassKind::BloomDown { .. } | PassKind::BloomUp { .. } => "bloom is off",
        _ => "not needed by this scene",
    }
}

/// A shadow map as depth fractions of its near-to-far range (what the panel shows).
fn capture(
    map: &coal_vk::renderer::ShadowMapReadback,
    scene: &coal_engine::frame::FrameScene,
) -> ShadowCapture {
    let (near, far) = map.near_far;
    let depth: Vec<f32> = map
        .depth
        .iter()
        .map(|&d| {
            if !d.is_finite() || d >= 1.0 {
                return f32::NAN;
            }
            if map.perspective {
                let (n, f) = (near.max(1e-6), far.max(near * 1.0001));
                let z = n * f / (f - d.clamp(0.0, 1.0) * (f - n)).max(n);
                ((z - n) / (f - n)).clamp(0.0, 1.0)
            } else {
                d.clamp(0.0, 1.0)
            }
        })
        .collect();
    // Shown at most 512 texels wide: each shown texel keeps the nearest depth of its block, so
    // thin casters stay visible, and the UI texture stays small (a 3072x2048 cube atlas would
    // be a 25 MB upload).
    let step = (map.width.max(map.height) as usize).div_ceil(512).max(1);
    let (w, h) = (map.width as usize, map.height as usize);
    let (sw, sh) = (w.div_ceil(step), h.div_ceil(step));
    let mut shown = vec![f32::NAN; sw * sh];
    for (i, d) in depth.iter().enumerate() {
        let (x, y) = (i % w / step, i / w / step);
        let s = &mut shown[y * sw + x];
        if d.is_finite() && (s.is_nan() || *d < *s) {
            *s = *d;
        }
    }
    let depth = shown;
    let kind = scene.lights.get(map.light).map_or_else(|| "light".to_string(), |l| format!("{:?}", l.kind));
    let label = if map.faces > 1 {
        format!("light {} ({kind}, {} cube faces)", map.light, map.faces)
    } else {
        format!("light {} ({kind})", map.light)
    };
    ShadowCapture { label: format!("{label} ({w}x{h})"), width: sw, height: sh, depth }
}

/// The editor's state for tests that drive the window from outside: where the viewport is,
/// where each named entity appears in it, the selection and the undo depth.
/// `counts`: the device's live objects (`coal bench soak --editor` and tests/soak.rs watch them
/// for growth), written with the process's resident memory.
fn write_report(
    path: &std::path::Path,
    editor: &Editor,
    window: PhysicalSize<u32>,
    frames: u32,
    counts: Option<coal_vk::context::ResourceCounts>,
) {
    let s = &editor.state;
    let rect = s.viewport_rect;
    let camera = s.camera.camera();
    let aspect = rect.width() / rect.height().max(1.0);
    let view_proj = camera.view_projection(aspect);
    let mut entities = Vec::new();
    for (e, name) in s.doc.scene.world.query::<&coal_engine::scene::Name>().iter() {
        let Some(world) = s.doc.world_transform(e) else { continue };
        let p = world.w_axis.truncate();
        let clip = view_proj * p.extend(1.0);
        let screen = (clip.w > 1e-6).then(|| {
            let ndc = clip.truncate() / clip.w;
            [
                rect.min.x + (ndc.x * 0.5 + 0.5) * rect.width(),
                rect.min.y + (ndc.y * 0.5 + 0.5) * rect.height(),
            ]
        });
        let bounds = s.doc.scene.world.get::<&coal_engine::scene::WorldBounds>(e).ok().map(|b| b.0);
        let centre = bounds.filter(|b| !b.is_empty()).map(|b| {
            let c = (b.min + b.max) * 0.5;
            let clip = view_proj * c.extend(1.0);
            let ndc = clip.truncate() / clip.w.max(1e-6);
            [
                rect.min.x + (ndc.x * 0.5 + 0.5) * rect.width(),
                rect.min.y + (ndc.y * 0.5 + 0.5) * rect.height(),
            ]
        });
        let intensity = s.doc.scene.world.get::<&coal_engine::scene::Light>(e).ok().map(|l| l.intensity);
        entities.push(format!(
            "{{\"name\":{:?},\"translation\":[{},{},{}],\"screen\":{},\"bounds_centre\":{},\"intensity\":{}}}",
            name.0,
            p.x,
            p.y,
            p.z,
            screen.map_or("null".into(), |s| format!("[{},{}]", s[0], s[1])),
            centre.map_or("null".into(), |s| format!("[{},{}]", s[0], s[1])),
            intensity.map_or("null".into(), |i| i.to_string()),
        ));
    }
    let selection = s
        .doc
        .selection
        .and_then(|e| s.doc.scene.world.get::<&coal_engine::scene::Name>(e).ok().map(|n| n.0.clone()));
    let text = format!(
        "{{\"frames\":{frames},\"window\":[{},{}],\"pixels_per_point\":1,\"viewport\":[{},{},{},{}],\"selection\":{},\"undo\":{},\"dirty\":{},\"loading\":{},\"title\":{:?},\"modal\":{},\"widgets\":{{{}}},\"entities\":[{}],\"counts\":{},\"resident_bytes\":{}}}\n",
        window.width,
        window.height,
        rect.min.x,
        rect.min.y,
        rect.width(),
        rect.height(),
        selection.map_or("null".into(), |n| format!("{n:?}")),
        s.doc.undo_len(),
        s.unsaved(),
        s.is_loading(),
        s.title(),
        s.modal_name().map_or("null".into(), |m| format!("{m:?}")),
        s.frame.widgets.iter().map(|(k, p)| format!("{k:?}:[{},{}]", p.x, p.y)).collect::<Vec<_>>().join(","),
        entities.join(","),
        counts.map_or("null".into(), |c| c.to_json()),
        coal_vk::context::resident_bytes().map_or("null".into(), |b| b.to_string()),
    );
    let _ = files::write_atomic(path, text.as_bytes());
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

impl ApplicationHandler for Host {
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
            let _ = state.on_window_event(&gpu.window, &event);
        }
        match event {
            WindowEvent::CloseRequested => self.editor.state.request_quit(),
            WindowEvent::Resized(size) => {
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
                if self.options.frames.is_some_and(|n| self.frames >= n) {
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
        event_loop.set_control_flow(ControlFlow::Poll);
        if let Some(gpu) = &self.gpu {
            gpu.window.request_redraw();
        }
    }

    fn exiting(&mut self, _event_loop: &ActiveEventLoop) {
        if let Some(gpu) = &self.gpu {
            let _ = gpu.device.wait_idle();
        }
        self.gpu = None;
    }
}
