//! `coal view`: the scene in a window with an orbit camera, through the swapchain target.
//!
//! Drag with the left button to orbit, wheel to zoom, middle (or shift + left) drag to pan,
//! Esc to quit. `--frames N` exits after N presented frames, for automation.

use crate::pipelining::UpdateThread;
use crate::scenes::LoadedScene;
use crate::CliError;
use coal_engine::profile::Profiler;
use coal_engine::OrbitController;
use coal_vk::context::{MessageLog, Validation};
use coal_vk::renderer::{FrameTarget, Renderer};
use coal_vk::sync::ImageAccess;
use coal_vk::targets::{
    create_window_device, resize_before_present, Exercise, ExerciseScript, ExerciseStep, Swapchain,
    SwapchainDesc, WindowChange, WindowDevice,
};
use std::path::PathBuf;
use std::sync::Arc;
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{Key, NamedKey};
use winit::window::{Window, WindowId};

/// What `coal view` was asked to do.
#[derive(Clone, Debug)]
pub struct ViewOptions {
    /// A model to view alone.
    pub model: Option<PathBuf>,
    /// A scene file to view; the demo scene when neither this nor `model` is given.
    pub scene: Option<PathBuf>,
    /// A Lua script that builds the scene and drives it each frame.
    pub script: Option<PathBuf>,
    /// Initial window size.
    pub size: (u32, u32),
    /// Exit after this many presented frames.
    pub frames: Option<u32>,
    /// Present with vsync (FIFO).
    pub vsync: bool,
    /// Window changes at given frames (the swapchain test); empty: none.
    pub exercise: ExerciseScript,
    /// Validation layer policy.
    pub validation: Validation,
    /// Render settings (`--set`).
    pub settings: coal_engine::settings::RenderSettings,
    /// Write a Chrome trace of the session here on exit.
    pub trace: Option<PathBuf>,
}

/// What a viewer session did, printed on exit.
#[derive(Clone, Debug, Default)]
pub struct ViewReport {
    /// Frames presented.
    pub presented: u32,
    /// Frames skipped because the window had no area.
    pub skipped: u32,
    /// Swapchain rebuilds after the first creation.
    pub recreations: u32,
    /// Times acquire or present reported the swapchain out of date or suboptimal.
    pub surface_reports: u32,
    /// Validation errors.
    pub validation_errors: usize,
    /// Validation warnings.
    pub validation_warnings: usize,
}

/// Whether a window system is reachable, judged from the environment as winit does.
pub fn display_available() -> bool {
    ["DISPLAY", "WAYLAND_DISPLAY"].iter().any(|v| std::env::var_os(v).is_some_and(|s| !s.is_empty()))
}

/// Runs the viewer until the window closes (or `frames` are presented).
pub fn run(options: &ViewOptions) -> Result<ViewReport, CliError> {
    if !display_available() {
        return Err(CliError::Input(
            "coal view: no display (DISPLAY and WAYLAND_DISPLAY are unset); render headless with `coal render --out image.png`".into(),
        ));
    }
    let scene = crate::headless::load_any(
        options.model.as_deref(),
        options.scene.as_deref(),
        options.script.as_deref(),
    )?;
    for w in &scene.warnings {
        eprintln!("warning: {w}");
    }
    let event_loop = EventLoop::new().map_err(|e| {
        CliError::Input(format!(
            "coal view: cannot open the display ({e}); render headless with `coal render --out image.png`"
        ))
    })?;
    let mut app = Viewer {
        options: options.clone(),
        orbit: OrbitController::from_camera(
            &scene.frame(options.size.0 as f32 / options.size.1 as f32).camera,
        ),
        fov_near: None,
        last_frame: None,
        scene: Some(scene),
        updates: None,
        profiler: Profiler::new(),
        state: None,
        error: None,
        report: ViewReport::default(),
        messages: None,
        mouse: MouseState::default(),
        input: coal_lua::Input::default(),
        exercise: Exercise::new(&options.exercise),
    };
    if options.trace.is_some() {
        app.profiler.start();
    }
    app.profiler.name_thread("main (events, plan, record, submit, present)");
    event_loop
        .run_app(&mut app)
        .map_err(|e| CliError::Input(format!("coal view: event loop failed: {e}")))?;
    // The device is gone by now (dropped in `exiting`), so leak reports are in the log.
    app.state = None;
    if let Some(updates) = app.updates.take() {
        updates.join();
    }
    if let Some(path) = &options.trace {
        app.profiler.stop();
        app.profiler
            .write_chrome_trace(path)
            .map_err(|e| CliError::Input(format!("{}: cannot write the trace: {e}", path.display())))?;
    }
    if let Some(messages) = &app.messages {
        app.report.validation_errors = messages.error_count();
        app.report.validation_warnings = messages.warning_count();
    }
    // The summary comes first, so a run that also failed otherwise still shows its messages.
    let validation = app.messages.as_ref().map_or(Ok(()), |m| crate::check_validation(m));
    if let Some(e) = app.error {
        return Err(e);
    }
    validation?;
    Ok(app.report)
}

#[derive(Default)]
struct MouseState {
    position: Option<(f64, f64)>,
    orbiting: bool,
    panning: bool,
    shift: bool,
}

/// The device-side state, created once the window exists. Field order is drop order: the
/// swapchain (and its surface) go before the window they present to.
struct GpuState {
    swapchain: Swapchain,
    renderer: Renderer,
    window: Arc<Window>,
}

struct Viewer {
    options: ViewOptions,
    /// The scene until the device is up; then it lives on the update thread.
    scene: Option<LoadedScene>,
    updates: Option<UpdateThread>,
    profiler: Profiler,
    orbit: OrbitController,
    state: Option<GpuState>,
    error: Option<CliError>,
    report: ViewReport,
    messages: Option<Arc<MessageLog>>,
    mouse: MouseState,
    /// What scripts see of the keyboard and mouse; the per-frame parts reset after each frame.
    input: coal_lua::Input,
    exercise: Exercise,
    /// The scene camera's field of view and near plane, kept while the orbit camera moves.
    fov_near: Option<(f32, f32)>,
    last_frame: Option<std::time::Instant>,
}

impl Viewer {
    fn create(&mut self, event_loop: &ActiveEventLoop) -> Result<GpuState, CliError> {
        let (w, h) = self.options.size;
        let attributes =
            Window::default_attributes().with_title("Coal").with_inner_size(PhysicalSize::new(w, h));
        let window = Arc::new(
            event_loop
                .create_window(attributes)
                .map_err(|e| CliError::Input(format!("coal view: cannot create a window: {e}")))?,
        );
        // SAFETY: the window is kept in `GpuState` and dropped after the swapchain and surface.
        let WindowDevice { device, surface, messages } =
            unsafe { create_window_device(window.as_ref(), self.options.validation)? };
        // Only a validated run reports (and is judged by) its messages.
        self.messages = device.instance.validation_enabled().then_some(messages);
        let mut renderer = Renderer::with_default_caches(&device)?;
        // The window opens at once and the textures arrive over the first frames.
        renderer.upload_budget = Some(coal_editor::host::UPLOAD_BUDGET);
        let Some(scene) = self.scene.take() else {
            return Err(CliError::Input("coal view: the scene was already handed over".into()));
        };
        renderer.upload(&scene.scene.assets)?;
        renderer.settings = crate::scenes::effective_settings(&scene.settings, &self.options.settings);
        renderer.profiler = self.profiler.clone();
        let updates = UpdateThread::spawn(scene, self.profiler.clone());
        let size = window.inner_size();
        updates.request(0.0, size.width.max(1) as f32 / size.height.max(1) as f32);
        self.updates = Some(updates);
        let size = window.inner_size();
        let swapchain = Swapchain::new(
            &device,
            surface,
            SwapchainDesc { width: size.width, height: size.height, vsync: self.options.vsync },
            coal_vk::renderer::FRAMES_IN_FLIGHT,
        )?;
        Ok(GpuState { swapchain, renderer, window })
    }

    fn draw(&mut self) -> Result<(), CliError> {
        let Some(state) = &mut self.state else { return Ok(()) };
        let slot = state.renderer.begin_frame()?;
        let Some(image) = state.swapchain.acquire(slot)? else {
            self.report.skipped += 1;
            return Ok(());
        };
        let Some(updates) = &self.updates else { return Ok(()) };
        let Some(mut frame) = updates.receive() else {
            return Err(CliError::Input("coal view: the update thread stopped".into()));
        };
        // The next frame's update and extraction run while this one is recorded and presented.
        let now = std::time::Instant::now();
        let dt = self.last_frame.map_or(0.0, |t| (now - t).as_secs_f32().min(0.25));
        self.last_frame = Some(now);
        let extent = image.target.extent;
        updates.request_with_input(dt, extent.width as f32 / extent.height.max(1) as f32, self.input.clone());
        self.input.keys_pressed.clear();
        self.input.keys_released.clear();
        self.input.buttons_pressed.clear();
        self.input.mouse_delta = [0.0; 2];
        self.input.scroll = 0.0;
        self.profiler.frame_marker(self.report.presented as u64);
        let (fov, near) = *self.fov_near.get_or_insert((frame.camera.fov_y, frame.camera.near));
        frame.camera = self.orbit.camera(fov, near);
        state.renderer.render(
            &frame,
            &FrameTarget {
                color: image.target,
                before: ImageAccess::Acquired,
                after: ImageAccess::Present,
                wait: Some(image.acquired),
                signal: Some(image.rendered),
                window: None,
            },
        )?;
        let frame = self.report.presented + self.report.skipped;
        if let Some(size) = self.exercise.before_present(frame) {
            resize_before_present(&state.swapchain, size, |size| request_size(&state.window, Some(size)))?;
        }
        {
            let _span = self.profiler.span("present");
            state.swapchain.present(&image)?;
        }
        self.report.presented += 1;
        self.report.recreations = state.swapchain.recreations();
        self.report.surface_reports = state.swapchain.surface_reports();
        Ok(())
    }

    /// The `--exercise` script's next step, once its frame has come.
    fn exercise(&mut self) {
        let Some(state) = &mut self.state else { return };
        if let Some(change) = self.exercise.at_frame_start(self.report.presented + self.report.skipped) {
            change.apply(&mut state.swapchain, |size| request_size(&state.window, size));
        }
    }
}

/// Asks the window system for an `--exercise` size (`None`: minimise).
fn request_size(window: &Window, size: Option<(u32, u32)>) {
    window.set_minimized(size.is_none());
    if let Some((w, h)) = size {
        let _ = window.request_inner_size(PhysicalSize::new(w, h));
    }
}

/// `--exercise` without a value: three resizes, then a minimise and a restore.
pub const DEFAULT_EXERCISE: &str = "8:320x200,16:200x300,24:288x256,32:min,40:256x256";

/// Parses `FRAME:WxH` (resize), `FRAME:min` (minimise) or `FRAME:late:WxH` (resize between
/// the frame's acquire and present) steps, comma-separated, frames increasing.
pub fn parse_exercise(s: &str) -> Result<ExerciseScript, String> {
    let mut steps: Vec<ExerciseStep> = Vec::new();
    for part in s.split(',') {
        let (at, what) = part
            .split_once(':')
            .ok_or_else(|| format!("'{part}' is not FRAME:WxH, FRAME:min or FRAME:late:WxH"))?;
        let at: u32 = at.trim().parse().map_err(|_| format!("'{at}' is not a frame number"))?;
        if steps.last().is_some_and(|last| last.at >= at) {
            return Err(format!("frame {at} does not come after the step before it"));
        }
        let after_minimise = steps.last().is_some_and(|last| last.change == WindowChange::Minimise);
        let change = match what.trim() {
            "min" => WindowChange::Minimise,
            late if late.starts_with("late:") => {
                if after_minimise {
                    // A minimised window presents nothing, so the step would never come.
                    return Err(format!("frame {at}: restore with FRAME:WxH before a late resize"));
                }
                let (w, h) = crate::parse_size(&late["late:".len()..])?;
                WindowChange::ResizeBeforePresent(w, h)
            }
            size => {
                let (w, h) = crate::parse_size(size)?;
                WindowChange::Resize(w, h)
            }
        };
        steps.push(ExerciseStep { at, change });
    }
    Ok(ExerciseScript(steps))
}

impl ApplicationHandler for Viewer {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.state.is_some() {
            return;
        }
        match self.create(event_loop) {
            Ok(state) => self.state = Some(state),
            Err(e) => {
                self.error = Some(e);
                event_loop.exit();
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::KeyboardInput { event, .. }
                if event.state == ElementState::Pressed
                    && event.logical_key == Key::Named(NamedKey::Escape) =>
            {
                event_loop.exit()
            }
            WindowEvent::KeyboardInput { event, .. } => {
                if let Some(name) = key_name(&event.logical_key) {
                    let down = event.state == ElementState::Pressed;
                    let held = self.input.keys_down.contains(&name);
                    if down && !held {
                        self.input.keys_down.push(name.clone());
                        self.input.keys_pressed.push(name);
                    } else if !down {
                        self.input.keys_down.retain(|k| *k != name);
                        self.input.keys_released.push(name);
                    }
                }
            }
            WindowEvent::ModifiersChanged(m) => self.mouse.shift = m.state().shift_key(),
            WindowEvent::Resized(size) => {
                if let Some(state) = &mut self.state {
                    if !self.exercise.withholds_resize((size.width, size.height)) {
                        state.swapchain.resize(size.width, size.height);
                    }
                }
            }
            WindowEvent::MouseInput { state, button, .. } => {
                let down = state == ElementState::Pressed;
                let name = match button {
                    MouseButton::Left => "left",
                    MouseButton::Right => "right",
                    MouseButton::Middle => "middle",
                    _ => "other",
                }
                .to_string();
                self.input.buttons_down.retain(|b| *b != name);
                if down {
                    self.input.buttons_down.push(name.clone());
                    self.input.buttons_pressed.push(name);
                }
                match button {
                    MouseButton::Left if self.mouse.shift => self.mouse.panning = down,
                    MouseButton::Left => self.mouse.orbiting = down,
                    MouseButton::Middle => self.mouse.panning = down,
                    _ => {}
                }
                if !down {
                    self.mouse.orbiting = false;
                    self.mouse.panning = false;
                }
            }
            WindowEvent::CursorMoved { position, .. } => {
                self.input.mouse_position = [position.x as f32, position.y as f32];
                if let Some((x, y)) = self.mouse.position {
                    let (dx, dy) = ((position.x - x) as f32, (position.y - y) as f32);
                    self.input.mouse_delta[0] += dx;
                    self.input.mouse_delta[1] += dy;
                    if self.mouse.orbiting {
                        self.orbit.orbit(dx, dy);
                    } else if self.mouse.panning {
                        let height = self.state.as_ref().map_or(1.0, |s| s.window.inner_size().height as f32);
                        self.orbit.pan(dx, dy, height);
                    }
                }
                self.mouse.position = Some((position.x, position.y));
            }
            WindowEvent::MouseWheel { delta, .. } => {
                let steps = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y,
                    MouseScrollDelta::PixelDelta(p) => (p.y / 40.0) as f32,
                };
                self.orbit.zoom(steps);
                self.input.scroll += steps;
            }
            WindowEvent::RedrawRequested => {
                self.exercise();
                if let Err(e) = self.draw() {
                    self.error = Some(e);
                    event_loop.exit();
                    return;
                }
                if self.options.frames.is_some_and(|n| self.report.presented >= n) {
                    event_loop.exit();
                }
            }
            _ => {}
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        event_loop.set_control_flow(ControlFlow::Poll);
        if let Some(state) = &self.state {
            state.window.request_redraw();
        }
    }

    fn exiting(&mut self, _event_loop: &ActiveEventLoop) {
        // Tear down while the window still exists: swapchain, renderer, then the device.
        self.state = None;
    }
}

/// The name scripts use for a key (lowercase: "w", "space", "shift", "up"...), as
/// coal-lua's input documents; None for keys without one.
fn key_name(key: &Key) -> Option<String> {
    match key {
        Key::Character(c) => Some(c.to_lowercase()),
        Key::Named(named) => {
            let name = match named {
                NamedKey::Space => "space",
                NamedKey::Enter => "enter",
                NamedKey::Tab => "tab",
                NamedKey::Backspace => "backspace",
                NamedKey::Shift => "shift",
                NamedKey::Control => "ctrl",
                NamedKey::Escape => "escape",
                NamedKey::Alt => "alt",
                NamedKey::ArrowUp => "up",
                NamedKey::ArrowDown => "down",
                NamedKey::ArrowLeft => "left",
                NamedKey::ArrowRight => "right",
                _ => return None,
            };
            Some(name.to_string())
        }
        _ => None,
    }
}
