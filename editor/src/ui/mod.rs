//! The editor's user interface: an egui_dock layout of panels over one [`EditorState`].
//!
//! Nothing here touches Vulkan: the host (a window with a swapchain, or egui_kittest in tests)
//! runs [`Editor::ui`] each frame, hands it the viewport image as a texture id and last
//! frame's figures in [`FrameInfo`], and carries out the [`Request`]s it leaves.

mod axis_widget;
mod box_select;
mod edit_selection;
mod gizmo;
mod icons;
mod inspector;
mod material_fields;
mod panels;
mod placement;
mod scene_tree;
mod view_camera;
mod viewport;

pub use gizmo::GizmoSpace;
pub use panels::shadow_image;
pub use view_camera::{SavedCameras, ViewCamera};

use crate::console::{Console, Level};
use crate::document::Document;
use crate::files::{self, Loading, Recent};
use coal_engine::frame::FrameScene;
use coal_engine::picking::BvhCache;
use coal_engine::settings::RenderSettings;
use egui::{Key, KeyboardShortcut, Modifiers};
use egui_dock::{DockArea, DockState, NodeIndex};
use hecs::Entity;
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;
use std::path::{Path, PathBuf};

/// A dockable panel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Tab {
    /// The rendered scene, gizmos and picking.
    Viewport,
    /// The hierarchy.
    Scene,
    /// The selection's components.
    Inspector,
    /// Every shadow-casting light's depth map.
    ShadowMaps,
    /// The render knobs.
    RenderSettings,
    /// This frame's compiled passes.
    RenderGraph,
    /// Frame times and per-pass GPU times.
    Profiler,
    /// Log lines and script errors.
    Console,
    /// Files under the scene's folder.
    Assets,
}

impl Tab {
    /// Every panel.
    pub const ALL: [Tab; 9] = [
        Tab::Viewport,
        Tab::Scene,
        Tab::Inspector,
        Tab::ShadowMaps,
        Tab::RenderSettings,
        Tab::RenderGraph,
        Tab::Profiler,
        Tab::Console,
        Tab::Assets,
    ];

    /// The tab's title.
    pub fn title(self) -> &'static str {
        match self {
            Tab::Viewport => "Viewport",
            Tab::Scene => "Scene",
            Tab::Inspector => "Inspector",
            Tab::ShadowMaps => "Shadow maps",
            Tab::RenderSettings => "Render settings",
            Tab::RenderGraph => "Render graph",
            Tab::Profiler => "Profiler",
            Tab::Console => "Console",
            Tab::Assets => "Assets",
        }
    }
}

/// The default layout: scene tree left, viewport centre, inspector right, tools below.
pub fn default_layout() -> DockState<Tab> {
    let mut dock = DockState::new(vec![Tab::Viewport]);
    let tree = dock.main_surface_mut();
    let [center, _left] = tree.split_left(NodeIndex::root(), 0.18, vec![Tab::Scene, Tab::Assets]);
    // The inspector's column is wide enough at 1280 points for a transform's three fields.
    let [center, _right] =
        tree.split_right(center, 0.68, vec![Tab::Inspector, Tab::RenderSettings, Tab::RenderGraph]);
    let [_center, _bottom] =
        tree.split_below(center, 0.70, vec![Tab::ShadowMaps, Tab::Console, Tab::Profiler]);
    dock
}

/// Play mode.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlayState {
    /// Editing; the update does not run.
    Stopped,
    /// Scripts and animation run every frame.
    Playing,
    /// Play mode, frozen (Step advances one frame).
    Paused,
}

/// What the UI asks its host to do (things that need the window or the device).
#[derive(Clone, Debug, PartialEq)]
pub enum Request {
    /// Write what the window shows to this PNG.
    Screenshot(PathBuf),
    /// Record a Chrome trace of the next frames into this file.
    RecordTrace(PathBuf),
    /// Close the window (after any unsaved-changes prompt).
    Quit,
    /// Put every panel back where the default layout has it.
    ResetLayout,
    /// Paste what the system clipboard holds (Edit > Paste: only the host can read it).
    Paste,
}

/// One pass of the last frame, for the render graph and profiler panels.
#[derive(Clone, Debug, Default)]
pub struct PassRow {
    /// Pass name.
    pub name: String,
    /// Images read (with how).
    pub reads: Vec<String>,
    /// Images written.
    pub writes: Vec<String>,
    /// Barriers before it.
    pub barriers: usize,
    /// Draws recorded.
    pub draws: usize,
}

/// Linear depth of one shadow map, for the shadow-map panel.
#[derive(Clone, Debug)]
pub struct ShadowCapture {
    /// Which light (and faces), and the map's own size.
    pub label: String,
    /// Width in texels.
    pub width: usize,
    /// Height in texels.
    pub height: usize,
    /// Depth as a fraction of the map's near-to-far range, row-major; NaN where nothing was drawn.
    pub depth: Vec<f32>,
    /// Each face's label ("light 2 Point +x") and region (min x, min y, max x, max y as
    /// fractions of the image).
    pub regions: Vec<(String, [f32; 4])>,
}

/// What the host measured of the last frames.
#[derive(Clone, Debug, Default)]
pub struct FrameInfo {
    /// Where some fields were drawn this frame (for the `--report` tests driving the window).
    pub widgets: Vec<(&'static str, egui::Pos2)>,
    /// Points each shown panel's content reaches past its right edge (negative: room to spare).
    pub overflow: Vec<(&'static str, f32)>,
    /// Kept passes in execution order.
    pub passes: Vec<PassRow>,
    /// Culled passes and why.
    pub culled: Vec<(String, String)>,
    /// Passes a frame with every pass forced would run that this scene's frame leaves out.
    pub omitted: Vec<(String, String)>,
    /// GPU milliseconds per pass of the last finished frame.
    pub gpu_ms: Vec<(String, f64)>,
    /// CPU milliseconds per stage of the last frame.
    pub cpu_ms: Vec<(String, f64)>,
    /// Whole-frame milliseconds, newest last.
    pub frame_ms: VecDeque<f32>,
    /// The device's name.
    pub device: String,
    /// Shadow maps of a recent frame (refreshed while the panel is visible).
    pub shadow_maps: Vec<ShadowCapture>,
    /// Bumped when `shadow_maps` is refreshed.
    pub shadow_generation: u64,
    /// The host's images of `shadow_maps` (at the panel's range), when it draws them itself.
    pub shadow_textures: Vec<egui::TextureId>,
    /// Whether a trace is being recorded now.
    pub tracing: bool,
    /// Scene meshes and textures waiting for a frame to upload them (meshes not drawn yet,
    /// materials showing placeholders).
    pub uploads_pending: coal_engine::plan::Uploads,
}

/// A question the editor is waiting on the user for.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Modal {
    /// The file path prompt of Open or Save As.
    File { save: bool, path: String },
    /// Unsaved changes: what to do once they are saved or discarded.
    Unsaved(AfterPrompt),
    /// A recovery file from a session that did not exit cleanly.
    Recover(PathBuf),
    /// The open scene's file changed on disk under unsaved edits (`scene_reload.rs`).
    ReloadScene(PathBuf),
}

/// What waits behind an unsaved-changes prompt.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum AfterPrompt {
    New,
    Open(PathBuf),
    Quit,
}

/// Everything the panels share: the document, the view, and the host's figures.
pub struct EditorState {
    /// The scene being edited.
    pub doc: Document,
    /// Render knobs (`--set`), edited live.
    pub settings: RenderSettings,
    /// The settings the editor was started with (`--set`): where each opened scene's own
    /// settings are applied.
    pub launch_settings: RenderSettings,
    /// The scene's settings as last saved or opened (changing them is an unsaved change).
    pub saved_settings: std::collections::BTreeMap<String, String>,
    /// The viewport's camera.
    pub camera: ViewCamera,
    /// The user's editor camera for each scene opened before (restored when it opens again).
    pub cameras: SavedCameras,
    /// Play mode.
    pub play: PlayState,
    play_snapshot: Option<Vec<(Entity, crate::document::EntityState)>>,
    step_once: bool,
    scripts: Option<coal_lua::ScriptHost>,
    /// Log and errors.
    pub console: Console,
    /// The host's figures of the last frame.
    pub frame: FrameInfo,
    /// The viewport image (set by the host each frame).
    pub viewport_texture: Option<egui::TextureId>,
    /// The viewport panel's size in physical pixels, as laid out last frame.
    pub viewport_size: [u32; 2],
    /// The viewport's screen rectangle (points), for input tests and the host.
    pub viewport_rect: egui::Rect,
    /// Hide everything but the viewport image (F11).
    pub fullscreen: bool,
    /// Requests for the host, drained by it each frame.
    pub requests: Vec<Request>,
    /// The folder the assets panel lists (the scene's folder).
    pub assets_root: PathBuf,
    /// Recently opened or saved scenes.
    pub recent: Recent,
    pub(crate) loading: Option<Loading>,
    /// Model files being read for adding (dropped or opened), in the order they came.
    pub(crate) imports: Vec<crate::imports::Import>,
    pub(crate) modal: Option<Modal>,
    pub(crate) gizmo: gizmo::GizmoState,
    pub(crate) tree: scene_tree::TreeState,
    pub(crate) shadows: panels::ShadowPanel,
    /// Set while the render graph panel is on screen: the host works out the omitted passes
    /// only then.
    pub(crate) graph_wanted: bool,
    pub(crate) bvh: BvhCache,
    /// Bumped when the document is replaced (New, Open, recovery): the host re-uploads.
    pub scene_generation: u64,
    /// Where autosaves go (None: no autosave).
    pub recovery_path: Option<PathBuf>,
    pub(crate) last_autosave: Option<std::time::Instant>,
    /// Seconds between autosaves.
    pub autosave_interval: f32,
    /// Set when the host may close the window (no unsaved changes, or the user said so).
    pub quit_confirmed: bool,
    /// The Lua input scripts see in play mode (the host fills it from the window).
    pub input: coal_lua::Input,
    /// What live reload has done (for the report).
    pub reloads: crate::live_reload::ReloadCounts,
    /// Set while the scene file loads again after it changed on disk.
    pub(crate) reloading: Option<crate::scene_reload::Reloading>,
}

/// The editor: its state and the dock layout.
pub struct Editor {
    /// Everything the panels share.
    pub state: EditorState,
    /// The panel layout.
    pub dock: DockState<Tab>,
}

impl Editor {
    /// An editor on `doc`.
    pub fn new(doc: Document, settings: RenderSettings) -> Editor {
        let assets_root = doc
            .path
            .as_deref()
            .and_then(Path::parent)
            .map(Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from("."));
        let camera = ViewCamera::framing(&doc.scene);
        Editor {
            state: EditorState {
                doc,
                saved_settings: coal_engine::scene_file::settings_map(&settings),
                launch_settings: settings.clone(),
                settings,
                camera,
                cameras: SavedCameras::default(),
                play: PlayState::Stopped,
                play_snapshot: None,
                step_once: false,
                scripts: None,
                console: Console::default(),
                frame: FrameInfo::default(),
                viewport_texture: None,
                viewport_size: [640, 360],
                viewport_rect: egui::Rect::NOTHING,
                fullscreen: false,
                requests: Vec::new(),
                assets_root,
                recent: Recent::default(),
                loading: None,
                imports: Vec::new(),
                modal: None,
                gizmo: gizmo::GizmoState::default(),
                tree: scene_tree::TreeState::default(),
                shadows: panels::ShadowPanel::default(),
                graph_wanted: false,
                bvh: BvhCache::default(),
                scene_generation: 0,
                recovery_path: None,
                last_autosave: None,
                autosave_interval: 60.0,
                quit_confirmed: false,
                input: coal_lua::Input::default(),
                reloads: Default::default(),
                reloading: None,
            },
            dock: default_layout(),
        }
    }

    /// Draws the whole editor into `ui` (the window's root) and handles its shortcuts.
    pub fn ui(&mut self, ui: &mut egui::Ui) {
        let state = &mut self.state;
        state.frame.widgets.clear();
        state.frame.overflow.clear();
        state.console.drain_incoming();
        state.input = lua_input(ui.ctx(), &state.input);
        state.poll_loading();
        state.poll_imports();
        state.shortcuts(ui.ctx());
        if state.fullscreen {
            egui::CentralPanel::default().frame(egui::Frame::NONE).show(ui, |ui| {
                viewport::show(state, ui);
            });
        } else {
            egui::Panel::top("menu").show(ui, |ui| state.menu_bar(ui));
            egui::Panel::bottom("status").show(ui, |ui| state.status_bar(ui));
            egui::CentralPanel::default().frame(egui::Frame::NONE).show(ui, |ui| {
                DockArea::new(&mut self.dock)
                    .show_add_buttons(false)
                    .show_leaf_close_all_buttons(false)
                    .show_inside(ui, &mut Viewer { state });
            });
        }
        self.state.modals(ui.ctx());
        if let Some(at) = self.state.requests.iter().position(|r| *r == Request::ResetLayout) {
            self.state.requests.remove(at);
            self.dock = default_layout();
        }
        // One slider or gizmo drag is one undo step: the run ends when the pointer lets go.
        if !ui.ctx().input(|i| i.pointer.any_down()) {
            self.state.doc.seal();
        }
    }

    /// Brings `tab` to the front of its leaf (opening it if it was closed).
    pub fn show_tab(&mut self, tab: Tab) {
        self.open_tab(tab);
        if let Some(path) = self.dock.find_tab(&tab) {
            let _ = self.dock.set_active_tab(path);
        }
    }

    /// Opens a tab that was closed (it goes to the focused leaf).
    pub fn open_tab(&mut self, tab: Tab) {
        if self.dock.find_tab(&tab).is_none() {
            self.dock.push_to_focused_leaf(tab);
        }
    }
}

struct Viewer<'a> {
    state: &'a mut EditorState,
}

impl egui_dock::TabViewer for Viewer<'_> {
    type Tab = Tab;

    fn title(&mut self, tab: &mut Tab) -> egui::WidgetText {
        tab.title().into()
    }

    fn ui(&mut self, ui: &mut egui::Ui, tab: &mut Tab) {
        let state = &mut *self.state;
        let visible = ui.clip_rect();
        match tab {
            Tab::Viewport => viewport::show(state, ui),
            Tab::Scene => scene_tree::show(state, ui),
            Tab::Inspector => inspector::show(state, ui),
            Tab::ShadowMaps => panels::shadow_maps(state, ui),
            Tab::RenderSettings => panels::render_settings(state, ui),
            Tab::RenderGraph => panels::render_graph(state, ui),
            Tab::Profiler => panels::profiler(state, ui),
            Tab::Console => panels::console(state, ui),
            Tab::Assets => panels::assets(state, ui),
        }
        // How far the panel's content reaches past its right edge (what a user sees cut off
        // unless they scroll): the report carries it for the layout tests.
        if *tab != Tab::Viewport {
            state.frame.overflow.push((tab.title(), ui.min_rect().max.x - visible.max.x));
        }
    }

    fn id(&mut self, tab: &mut Tab) -> egui::Id {
        egui::Id::new(tab.title())
    }

    fn scroll_bars(&self, tab: &Tab) -> [bool; 2] {
        match tab {
            Tab::Viewport => [false, false],
            _ => [true, true],
        }
    }

    fn is_closeable(&self, tab: &Tab) -> bool {
        *tab != Tab::Viewport
    }
}

/// The keyboard and mouse as scripts read them (coal-lua's names), from egui's input.
fn lua_input(ctx: &egui::Context, previous: &coal_lua::Input) -> coal_lua::Input {
    let name = |k: &Key| -> String {
        match k {
            Key::ArrowUp => "up".into(),
            Key::ArrowDown => "down".into(),
            Key::ArrowLeft => "left".into(),
            Key::ArrowRight => "right".into(),
            other => other.name().to_ascii_lowercase(),
        }
    };
    ctx.input(|i| {
        let mut keys_down: Vec<String> = i.keys_down.iter().map(name).collect();
        for (held, key) in
            [(i.modifiers.shift, "shift"), (i.modifiers.ctrl, "ctrl"), (i.modifiers.alt, "alt")]
        {
            if held {
                keys_down.push(key.into());
            }
        }
        keys_down.sort();
        let keys_pressed = keys_down.iter().filter(|k| !previous.keys_down.contains(k)).cloned().collect();
        let keys_released = previous.keys_down.iter().filter(|k| !keys_down.contains(k)).cloned().collect();
        let buttons = [
            (egui::PointerButton::Primary, "left"),
            (egui::PointerButton::Secondary, "right"),
            (egui::PointerButton::Middle, "middle"),
        ];
        let ppp = i.pixels_per_point;
        let pos = i.pointer.latest_pos().map_or(previous.mouse_position, |p| [p.x * ppp, p.y * ppp]);
        coal_lua::Input {
            keys_pressed,
            keys_released,
            keys_down,
            mouse_position: pos,
            mouse_delta: [i.pointer.delta().x * ppp, i.pointer.delta().y * ppp],
            buttons_down: buttons
                .iter()
                .filter(|(b, _)| i.pointer.button_down(*b))
                .map(|(_, n)| n.to_string())
                .collect(),
            buttons_pressed: buttons
                .iter()
                .filter(|(b, _)| i.pointer.button_pressed(*b))
                .map(|(_, n)| n.to_string())
                .collect(),
            scroll: i.smooth_scroll_delta.y / 50.0,
        }
    })
}

const UNDO: KeyboardShortcut = KeyboardShortcut::new(Modifiers::COMMAND, Key::Z);
const REDO: KeyboardShortcut = KeyboardShortcut::new(Modifiers::COMMAND.plus(Modifiers::SHIFT), Key::Z);
const REDO_Y: KeyboardShortcut = KeyboardShortcut::new(Modifiers::COMMAND, Key::Y);
const SAVE: KeyboardShortcut = KeyboardShortcut::new(Modifiers::COMMAND, Key::S);
const OPEN: KeyboardShortcut = KeyboardShortcut::new(Modifiers::COMMAND, Key::O);
const NEW: KeyboardShortcut = KeyboardShortcut::new(Modifiers::COMMAND, Key::N);
const QUIT: KeyboardShortcut = KeyboardShortcut::new(Modifiers::COMMAND, Key::Q);
const DUPLICATE: KeyboardShortcut = KeyboardShortcut::new(Modifiers::COMMAND, Key::D);

impl EditorState {
    /// The window title: the scene's file name, `*` while it has unsaved changes.
    pub fn title(&self) -> String {
        let file = |p: &Path| p.file_name().map(|n| n.to_string_lossy().into_owned());
        let name = match (&self.doc.path, &self.doc.template) {
            (Some(p), _) => file(p).unwrap_or_default(),
            (None, Some(t)) => format!("{} (template, read-only)", file(t).unwrap_or_default()),
            (None, None) => "untitled".to_string(),
        };
        format!("{}{} - Coal", name, if self.unsaved() { " *" } else { "" })
    }

    fn shortcuts(&mut self, ctx: &egui::Context) {
        // Text fields keep their own Ctrl+Z and letters.
        let typing = ctx.text_edit_focused();
        let mut undo = false;
        let mut redo = false;
        ctx.input_mut(|i| {
            // Most specific first: Ctrl+Shift+Z also matches Ctrl+Z's logical modifiers.
            if i.consume_shortcut(&REDO) || i.consume_shortcut(&REDO_Y) {
                redo = true;
            }
            if i.consume_shortcut(&UNDO) {
                undo = true;
            }
        });
        if !typing {
            if undo {
                self.undo();
            }
            if redo {
                self.redo();
            }
        }
        let (save, open, new, duplicate, quit) = ctx.input_mut(|i| {
            (
                i.consume_shortcut(&SAVE),
                i.consume_shortcut(&OPEN),
                i.consume_shortcut(&NEW),
                i.consume_shortcut(&DUPLICATE),
                i.consume_shortcut(&QUIT),
            )
        });
        if quit {
            self.request_quit();
        }
        if save {
            self.save();
        }
        if open {
            self.modal = Some(Modal::File { save: false, path: self.default_dialog_path() });
        }
        if new {
            self.new_scene();
        }
        if duplicate && !typing {
            self.duplicate_selection();
        }
        self.clipboard_keys(ctx);
        let (f11, f12) = ctx.input(|i| (i.key_pressed(Key::F11), i.key_pressed(Key::F12)));
        if f11 {
            self.fullscreen = !self.fullscreen;
        }
        if f12 {
            let path = files::timestamped("coal-screenshot", "png");
            self.requests.push(Request::Screenshot(path));
        }
    }

    /// Undoes the last edit (stops play mode first: its changes are not edits).
    pub fn undo(&mut self) {
        self.stop();
        if self.doc.undo() {
            self.console.push(Level::Info, "Undo".to_string(), None);
        }
    }

    /// Redoes the last undone edit (stopping play mode first).
    pub fn redo(&mut self) {
        self.stop();
        if self.doc.redo() {
            self.console.push(Level::Info, "Redo".to_string(), None);
        }
    }

    /// Logs a refused edit.
    pub(crate) fn report(&mut self, result: Result<(), crate::document::EditError>, what: &str) {
        if let Err(e) = result {
            self.console.push(Level::Warn, format!("{what}: {e}"), None);
        }
    }

    fn menu_bar(&mut self, ui: &mut egui::Ui) {
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| {
                if ui.button("New (Ctrl+N)").clicked() {
                    self.new_scene();
                }
                if ui.button("Open... (Ctrl+O)").clicked() {
                    self.modal = Some(Modal::File { save: false, path: self.default_dialog_path() });
                }
                if ui.button("Save (Ctrl+S)").clicked() {
                    self.save();
                }
                if ui.button("Save As...").clicked() {
                    self.modal = Some(Modal::File { save: true, path: self.default_dialog_path() });
                }
                ui.menu_button("Recent", |ui| {
                    let recent = self.recent.paths.clone();
                    if recent.is_empty() {
                        ui.label("(none)");
                    }
                    for p in recent {
                        if ui.button(p.display().to_string()).clicked() {
                            self.open(p);
                        }
                    }
                });
                ui.separator();
                if ui.button("Quit (Ctrl+Q)").clicked() {
                    self.request_quit();
                }
            });
            let window = ui.menu_button("Window", |ui| {
                let reset = ui.button("Reset layout").on_hover_text("Every panel back where it starts");
                self.frame.widgets.push(("menu.reset_layout", reset.rect.center()));
                if reset.clicked() {
                    self.requests.push(Request::ResetLayout);
                    ui.close();
                }
            });
            self.frame.widgets.push(("menu.window", window.response.rect.center()));
            ui.menu_button("Edit", |ui| self.edit_menu(ui));
            ui.separator();
            let label = match self.play {
                PlayState::Stopped => "Play",
                PlayState::Playing => "Pause",
                PlayState::Paused => "Resume",
            };
            if ui.button(label).clicked() {
                self.toggle_play();
            }
            if ui.add_enabled(self.play != PlayState::Stopped, egui::Button::new("Step")).clicked() {
                self.step();
            }
            if ui.add_enabled(self.play != PlayState::Stopped, egui::Button::new("Stop")).clicked() {
                self.stop();
            }
            ui.separator();
            for (mode, label) in [
                (gizmo::GizmoKind::Translate, "Move (W)"),
                (gizmo::GizmoKind::Rotate, "Rotate (E)"),
                (gizmo::GizmoKind::Scale, "Scale (R)"),
            ] {
                ui.selectable_value(&mut self.gizmo.kind, mode, label);
            }
            ui.menu_button("Snap", |ui| {
                ui.label("Steps while Ctrl is held");
                let (d, a, sc) = &mut self.gizmo.snap;
                ui.add(egui::DragValue::new(d).speed(0.01).range(0.001..=100.0).prefix("move ").suffix(" m"));
                ui.add(
                    egui::DragValue::new(a).speed(0.5).range(0.1..=180.0).prefix("rotate ").suffix(" deg"),
                );
                ui.add(egui::DragValue::new(sc).speed(0.01).range(0.001..=10.0).prefix("scale "));
            });
            let space = match self.gizmo.space {
                GizmoSpace::World => "World",
                GizmoSpace::Local => "Local",
            };
            if ui.button(space).on_hover_text("Gizmo space").clicked() {
                self.gizmo.space = match self.gizmo.space {
                    GizmoSpace::World => GizmoSpace::Local,
                    GizmoSpace::Local => GizmoSpace::World,
                };
            }
        });
    }

    fn status_bar(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            if let Some(loading) = &self.loading {
                ui.add(egui::ProgressBar::new(loading.fraction()).desired_width(240.0).text(loading.text()));
                ui.ctx().request_repaint();
            }
            for import in &self.imports {
                ui.spinner();
                ui.label(format!("Importing {}", import.name()));
            }
            let pending = self.frame.uploads_pending;
            let parts: Vec<String> = [(pending.meshes, "meshes"), (pending.textures, "textures")]
                .iter()
                .filter(|(n, _)| *n > 0)
                .map(|(n, what)| format!("{n} {what}"))
                .collect();
            if !parts.is_empty() {
                ui.label(format!("Uploading {}", parts.join(", ")));
            }
            let ms = self.frame.frame_ms.back().copied().unwrap_or(0.0);
            ui.label(format!("{:.1} ms", ms));
            ui.label(format!("{} entities", self.doc.scene.world.len()));
            if let Some(label) = self.doc.undo_label() {
                ui.label(format!("last edit: {label}"));
            }
            if let Some(line) = self.console.entries().last() {
                ui.label(&line.text);
            }
        });
    }

    /// Starts, pauses or resumes play mode.
    pub fn toggle_play(&mut self) {
        self.play = match self.play {
            PlayState::Stopped => {
                self.play_snapshot = Some(self.doc.snapshot());
                self.doc.recording = false;
                self.scripts = None;
                PlayState::Playing
            }
            PlayState::Playing => PlayState::Paused,
            PlayState::Paused => PlayState::Playing,
        };
    }

    /// Starts every script again from its file at the next update (play mode).
    pub fn restart_scripts(&mut self) {
        self.scripts = None;
        self.console.push(Level::Info, "Scripts restarted".into(), None);
    }

    /// Advances a paused game by one frame.
    pub fn step(&mut self) {
        if self.play == PlayState::Playing {
            self.play = PlayState::Paused;
        }
        self.step_once = true;
    }

    /// Leaves play mode, restoring the scene as it was when Play was pressed.
    pub fn stop(&mut self) {
        if let Some(snapshot) = self.play_snapshot.take() {
            self.doc.restore_snapshot(&snapshot);
        }
        self.scripts = None;
        self.doc.recording = true;
        self.play = PlayState::Stopped;
    }

    /// Runs one update: the scene's scripts and animation in play mode (by `dt` seconds), only
    /// transform propagation otherwise. Called by the host before extracting the frame.
    pub fn update(&mut self, dt: f32) {
        let running = self.play == PlayState::Playing || std::mem::take(&mut self.step_once);
        let has_scripts = self.doc.scene.world.query::<&coal_lua::Script>().iter().next().is_some();
        if self.play != PlayState::Stopped && running {
            let dt = if self.play == PlayState::Paused { 1.0 / 60.0 } else { dt };
            if has_scripts {
                let host = self.scripts.get_or_insert_with(|| coal_lua::ScriptHost::new(Default::default()));
                let update = host.update(&mut self.doc.scene, dt, &self.input);
                if update.assets_changed {
                    self.doc.assets_version += 1;
                }
                for e in update.errors {
                    self.console.push_script_error(&e);
                }
                for line in host.take_log() {
                    self.console.push_script_log(&line);
                }
                for w in host.take_warnings() {
                    self.console.push(Level::Warn, w, None);
                }
            } else {
                self.doc.scene.update(dt);
            }
        } else {
            self.doc.scene.propagate_transforms();
        }
        self.autosave();
    }

    /// The frame to render at `aspect`, seen from the editor camera.
    pub fn frame_scene(&self, aspect: f32) -> FrameScene {
        let mut frame = self.doc.scene.extract(aspect);
        frame.camera = self.camera.camera();
        frame
    }

    fn default_dialog_path(&self) -> String {
        match (&self.doc.path, &self.doc.template) {
            (Some(p), _) => p.display().to_string(),
            (None, Some(t)) => files::template_save_path(t).display().to_string(),
            (None, None) => self.assets_root.join("untitled.scene.ron").display().to_string(),
        }
    }

    /// Saves to the document's file (Save As when it has none).
    pub fn save(&mut self) {
        match self.doc.path.clone() {
            Some(path) => self.save_as(path),
            None => self.modal = Some(Modal::File { save: true, path: self.default_dialog_path() }),
        }
    }

    /// Saves to `path` (atomically: a temporary file renamed over it) and makes it the file.
    pub fn save_as(&mut self, path: PathBuf) {
        if self.play != PlayState::Stopped {
            self.console.push(Level::Warn, "Stop play mode before saving".into(), None);
            return;
        }
        if is_model_file(&path) {
            let message = format!("{} is a model file: save the scene to a .scene.ron file", path.display());
            self.console.push(Level::Warn, message, None);
            self.modal = Some(Modal::File { save: true, path: self.default_dialog_path() });
            return;
        }
        if files::opens_as_template(&path) {
            // Shipped and read-only files are never written: ask for another path.
            self.console.push(
                Level::Warn,
                format!(
                    "{} is read-only to the editor (a shipped or read-only file): choose another path",
                    path.display()
                ),
                None,
            );
            let suggestion = files::template_save_path(&path).display().to_string();
            self.modal = Some(Modal::File { save: true, path: suggestion });
            return;
        }
        let scene = &self.doc.scene;
        let script = |e: hecs::Entity, id: &dyn Fn(hecs::Entity) -> Option<u32>| {
            coal_lua::script_attachment(scene, e, id)
        };
        let extras = coal_engine::scene_file::SaveExtras { settings: Some(&self.settings), script: &script };
        match coal_engine::scene_file::save_scene_file(scene, &path, self.doc.source.as_ref(), &extras) {
            Ok(source) => {
                self.console.push(Level::Info, format!("Saved {}", path.display()), None);
                self.doc.source = Some(source);
                self.doc.path = Some(path.clone());
                self.doc.template = None;
                self.doc.mark_saved();
                self.saved_settings = coal_engine::scene_file::settings_map(&self.settings);
                self.recent.add(&path);
                if let Some(r) = &self.recovery_path {
                    let _ = std::fs::remove_file(r);
                }
            }
            Err(e) => self.console.push(Level::Error, format!("Save failed: {e}"), None),
        }
    }

    /// Starts a new empty scene (after asking about unsaved changes).
    pub fn new_scene(&mut self) {
        if self.unsaved() {
            self.modal = Some(Modal::Unsaved(AfterPrompt::New));
            return;
        }
        self.stop();
        self.settings = RenderSettings { grid: self.settings.grid, ..self.launch_settings.clone() };
        self.saved_settings = coal_engine::scene_file::settings_map(&self.settings);
        self.replace_document(Document::new(coal_engine::scene::Scene::default(), None));
    }

    /// Opens a scene file: loading runs on a thread, the progress shows in the status bar.
    pub fn open(&mut self, path: PathBuf) {
        if self.unsaved() {
            self.modal = Some(Modal::Unsaved(AfterPrompt::Open(path)));
            return;
        }
        self.stop();
        if coal_engine::gltf::is_gltf_path(&path) {
            // A model is not a scene: it opens into a new, untitled one, so Save asks where
            // the scene goes and never writes over the model.
            self.new_scene();
            self.console.push(Level::Info, format!("Opening {} into a new scene", path.display()), None);
            return self.add_gltf(&path, None);
        }
        self.console.push(Level::Info, format!("Opening {}", path.display()), None);
        self.loading = Some(Loading::start(path));
    }

    /// Asks to close the window; unsaved changes prompt first.
    pub fn request_quit(&mut self) {
        if self.unsaved() && !self.quit_confirmed {
            self.modal = Some(Modal::Unsaved(AfterPrompt::Quit));
        } else {
            self.quit_confirmed = true;
            self.requests.push(Request::Quit);
        }
    }

    /// Keeps the editor camera of the open scene with the user's settings (written by
    /// [`SavedCameras::save`]).
    pub fn remember_camera(&mut self) {
        if let Some(key) = camera_key(&self.doc) {
            self.cameras.put(key, &self.camera);
        }
    }

    /// Makes `doc` the edited document, seen from the camera the user left it with.
    pub fn replace_document(&mut self, doc: Document) {
        if let Some(dir) = doc.path.as_deref().or(doc.template.as_deref()).and_then(Path::parent) {
            self.assets_root = dir.to_path_buf();
        }
        self.remember_camera();
        let fresh = ViewCamera::framing(&doc.scene);
        self.camera =
            camera_key(&doc).and_then(|key| self.cameras.get(&key, fresh.fov_y, fresh.near)).unwrap_or(fresh);
        self.doc = doc;
        self.scene_generation += 1;
        // A model read for the scene that was open does not land in this one.
        for import in self.imports.drain(..) {
            let message = format!("{}: not added (another scene was opened)", import.path.display());
            self.console.push(Level::Info, message, None);
        }
        self.bvh = BvhCache::default();
    }

    /// Whether the document or the scene's render settings changed since the last save.
    pub fn unsaved(&self) -> bool {
        self.doc.dirty() || coal_engine::scene_file::settings_map(&self.settings) != self.saved_settings
    }

    /// The prompt on screen, by name (`save_as`, `open`, `unsaved`, `recover`), for reports.
    pub fn modal_name(&self) -> Option<&'static str> {
        self.modal.as_ref().map(|m| match m {
            Modal::File { save: true, .. } => "save_as",
            Modal::File { save: false, .. } => "open",
            Modal::Unsaved(_) => "unsaved",
            Modal::Recover(_) => "recover",
            Modal::ReloadScene(_) => "reload_scene",
        })
    }

    /// Test hook (`COAL_TEST_SAVE_LOOP`): moves the first entity a little and saves, then
    /// autosaves, ten times, so that a test killing the process lands in the middle of writes.
    pub fn save_and_autosave_in_a_loop(&mut self) {
        for _ in 0..10 {
            let first = self
                .doc
                .scene
                .world
                .query::<&coal_engine::scene::Transform>()
                .iter()
                .map(|(e, _)| e)
                .min_by_key(|e| e.id());
            if let Some(e) = first {
                if let Ok(mut t) = self.doc.scene.world.get::<&mut coal_engine::scene::Transform>(e) {
                    t.translation.x += 0.001;
                }
            }
            self.save();
            if let Some(path) = self.recovery_path.clone() {
                if let Err(e) = files::write_recovery(&path, &self.doc, &self.settings) {
                    self.console.push(Level::Warn, format!("Autosave failed: {e}"), None);
                }
            }
        }
    }

    /// Whether a scene is loading, or a model file being read to add.
    pub fn is_loading(&self) -> bool {
        self.loading.is_some() || !self.imports.is_empty()
    }

    pub(crate) fn poll_loading(&mut self) {
        let Some(loading) = &mut self.loading else { return };
        let Some(result) = loading.poll() else { return };
        let path = loading.path.clone();
        self.loading = None;
        let reload = self.reloading.take();
        let mut failure = None;
        match result {
            Ok(loaded) => {
                for w in &loaded.warnings {
                    self.console.push(Level::Warn, w.clone(), None);
                }
                self.settings = RenderSettings { grid: self.settings.grid, ..self.launch_settings.clone() };
                for w in coal_engine::scene_file::apply_settings(&mut self.settings, &loaded.settings) {
                    self.console.push(Level::Warn, format!("{}: {w}", path.display()), None);
                }
                self.saved_settings = coal_engine::scene_file::settings_map(&self.settings);
                let template = files::opens_as_template(&path);
                if template {
                    self.console.push(
                        Level::Info,
                        format!(
                            "Opened {} as a template: it is never written; Save asks for a new file",
                            path.display()
                        ),
                        None,
                    );
                } else {
                    self.console.push(Level::Info, format!("Opened {}", path.display()), None);
                }
                self.recent.add(&path);
                let mut doc = files::document_of(loaded, (!template).then(|| path.clone()));
                doc.template = template.then_some(path);
                self.replace_document(doc);
            }
            Err(e) if reload.is_some() => failure = Some(e.to_string()),
            Err(e) => self.console.push(Level::Error, format!("Open failed: {e}"), None),
        }
        if let Some(selected) = reload {
            self.reload_finished(selected, failure);
        }
    }

    /// When the next autosave is due, if there is something to save (an idle editor wakes for
    /// it).
    pub fn autosave_due(&self) -> Option<std::time::Instant> {
        self.recovery_path.as_ref()?;
        let last = self.last_autosave?;
        let interval = std::time::Duration::try_from_secs_f32(self.autosave_interval).ok()?;
        (self.unsaved() && self.play == PlayState::Stopped).then(|| last.checked_add(interval)).flatten()
    }

    fn autosave(&mut self) {
        let Some(path) = self.recovery_path.clone() else { return };
        let now = std::time::Instant::now();
        let last = *self.last_autosave.get_or_insert(now);
        if now.duration_since(last).as_secs_f32() < self.autosave_interval {
            return;
        }
        self.last_autosave = Some(now);
        if !self.unsaved() || self.play != PlayState::Stopped {
            return;
        }
        match files::write_recovery(&path, &self.doc, &self.settings) {
            Ok(()) => self.console.push(Level::Debug, format!("Autosaved to {}", path.display()), None),
            Err(e) => self.console.push(Level::Warn, format!("Autosave failed: {e}"), None),
        }
    }

    fn modals(&mut self, ctx: &egui::Context) {
        let Some(modal) = self.modal.clone() else { return };
        let mut close = false;
        match modal {
            Modal::File { save, path } => {
                let mut path = path;
                let mut chosen = None;
                egui::Modal::new(egui::Id::new("file dialog")).show(ctx, |ui| {
                    ui.heading(if save { "Save scene as" } else { "Open scene" });
                    let field = ui.add(egui::TextEdit::singleline(&mut path).desired_width(420.0));
                    if field.lost_focus() && ui.input(|i| i.key_pressed(Key::Enter)) {
                        chosen = Some(PathBuf::from(&path));
                    }
                    ui.label("Scenes in the project folder:");
                    egui::ScrollArea::vertical().max_height(200.0).show(ui, |ui| {
                        for p in files::scene_files(&self.assets_root) {
                            if ui.selectable_label(false, p.display().to_string()).clicked() {
                                path = p.display().to_string();
                            }
                        }
                    });
                    ui.horizontal(|ui| {
                        if ui.button(if save { "Save" } else { "Open" }).clicked() {
                            chosen = Some(PathBuf::from(&path));
                        }
                        if ui.button("Cancel").clicked() {
                            close = true;
                        }
                    });
                });
                if let Some(p) = chosen {
                    self.modal = None;
                    if save {
                        self.save_as(p);
                    } else {
                        self.open(p);
                    }
                    return;
                }
                if !close {
                    self.modal = Some(Modal::File { save, path });
                }
            }
            Modal::Unsaved(after) => {
                let mut choice = None;
                egui::Modal::new(egui::Id::new("unsaved")).show(ctx, |ui| {
                    ui.heading("Unsaved changes");
                    ui.label(format!("Save the changes to {}?", self.title().trim_end_matches(" - Coal")));
                    ui.horizontal(|ui| {
                        if ui.button("Save").clicked() {
                            choice = Some(0);
                        }
                        if ui.button("Discard").clicked() {
                            choice = Some(1);
                        }
                        if ui.button("Cancel").clicked() {
                            choice = Some(2);
                        }
                    });
                });
                match choice {
                    Some(0) => {
                        self.modal = None;
                        self.save();
                        if !self.unsaved() {
                            self.after_prompt(after);
                        }
                    }
                    Some(1) => {
                        self.modal = None;
                        self.doc.mark_saved();
                        self.saved_settings = coal_engine::scene_file::settings_map(&self.settings);
                        self.after_prompt(after);
                    }
                    Some(_) => close = true,
                    None => {}
                }
            }
            Modal::Recover(path) => {
                let mut choice = None;
                egui::Modal::new(egui::Id::new("recover")).show(ctx, |ui| {
                    ui.heading("Recover unsaved changes?");
                    ui.label(format!(
                        "The last session did not exit cleanly. A recovery file was left at {}.",
                        path.display()
                    ));
                    ui.horizontal(|ui| {
                        if ui.button("Restore").clicked() {
                            choice = Some(true);
                        }
                        if ui.button("Discard").clicked() {
                            choice = Some(false);
                        }
                    });
                });
                match choice {
                    Some(true) => {
                        close = true;
                        match files::read_recovery(&path) {
                            Ok((doc, settings)) => {
                                for w in
                                    coal_engine::scene_file::apply_settings(&mut self.settings, &settings)
                                {
                                    self.console.push(Level::Warn, w, None);
                                }
                                // The scene the command line asked for may still be loading: the
                                // restored one replaces it, so that load must not land later.
                                self.loading = None;
                                self.console.push(Level::Info, "Restored the recovery file".into(), None);
                                self.replace_document(doc);
                            }
                            Err(e) => self.console.push(Level::Error, e, None),
                        }
                    }
                    Some(false) => {
                        close = true;
                        let _ = std::fs::remove_file(&path);
                    }
                    None => {}
                }
            }
            Modal::ReloadScene(path) => close = self.reload_prompt(ctx, &path),
        }
        if close {
            self.modal = None;
        }
    }

    fn after_prompt(&mut self, after: AfterPrompt) {
        match after {
            AfterPrompt::New => self.new_scene(),
            AfterPrompt::Open(p) => self.open(p),
            AfterPrompt::Quit => {
                self.quit_confirmed = true;
                self.requests.push(Request::Quit);
            }
        }
    }

    /// Selects the first entity named `name`; false when there is none.
    pub fn select_by_name(&mut self, name: &str) -> bool {
        let world = &self.doc.scene.world;
        let found =
            world.query::<&coal_engine::scene::Name>().iter().find(|(_, n)| n.0 == name).map(|(e, _)| e);
        self.doc.selection.set(found);
        found.is_some()
    }

    /// Offers to restore `recovery` (a file an unclean exit left behind).
    pub fn offer_recovery(&mut self, recovery: PathBuf) {
        self.modal = Some(Modal::Recover(recovery));
    }
}

/// What a scene's editor camera is kept under: its file, or the template it was opened from.
fn camera_key(doc: &Document) -> Option<String> {
    let path = doc.path.as_deref().or(doc.template.as_deref())?;
    let path = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
    Some(path.display().to_string())
}

/// A glTF or OBJ file: never the target of a scene save, which would overwrite the model.
fn is_model_file(path: &std::path::Path) -> bool {
    let obj = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("obj"));
    obj || coal_engine::gltf::is_gltf_path(path)
}
