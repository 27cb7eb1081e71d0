//! coal-editor: Coal's native editor.
//!
//! A winit window whose frames are the render graph's image of the scene (the viewport) under
//! docked egui panels: scene tree, inspector, shadow maps, render settings, render graph,
//! profiler, console and assets. Every edit goes through [`document::Document`], which makes it
//! undoable; [`ui::Editor`] is the whole UI without a window, so egui_kittest drives it in tests.
#![warn(missing_docs)]

pub mod clipboard;
pub mod console;
pub mod document;
pub mod files;
mod group_edit;
pub mod host;
pub mod imports;
pub mod live_reload;
mod redraw;
mod report;
mod scene_reload;
pub mod selection;
mod shared_edit;
mod step_name;
pub mod ui;
pub mod ui_frame;

pub use document::Document;
pub use host::{editor_settings, run, EditError, EditOptions, EditReport, BENCH_WARM_UP};
pub use redraw::IdleFigure;
pub use ui::{Editor, EditorState, PlayState, Tab};
