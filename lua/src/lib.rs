//! Coal's Lua scripting: the scene API scripts see, the sandbox they run in, and the host that
//! runs them every frame and reloads them when their files change.
//!
//! This crate owns the Lua side of the engine (mlua on a vendored Lua 5.4). It must not decide
//! what is drawn or touch the GPU, and it never writes to the world directly during an update:
//! every spawn and component write a script makes goes into the engine's [`SceneCommands`]
//! queue and is applied at the end of the update, like any Rust system's.
//!
//! Scripts come from scene files people share, so each script file runs in its own sandboxed
//! Lua state: only `string`, `table`, `math`, `utf8`, `coroutine` and the safe base functions,
//! a memory limit per state and an instruction budget per call (see [`ScriptLimits`]). An error
//! stops that script only; it is logged and returned to the host as a [`ScriptError`].
//!
//! ```no_run
//! use coal_lua::{build_scene_from_script, Input};
//!
//! let (mut scene, mut host) = build_scene_from_script("assets/scripts/demo.lua".as_ref())?;
//! for _ in 0..60 {
//!     let update = host.update(&mut scene, 1.0 / 60.0, &Input::default());
//!     for error in &update.errors {
//!         eprintln!("{error}");
//!     }
//! }
//! # Ok::<(), coal_lua::ScriptError>(())
//! ```
//!
//! [`SceneCommands`]: coal_engine::scene::commands::SceneCommands

#![warn(missing_docs)]
#![warn(unsafe_op_in_unsafe_fn)]

mod api;
mod asset_cache;
mod attachment;
pub mod bench;
mod budget;
mod context;
mod error;
mod file;
mod host;
mod input;
mod limits;
mod plain;
mod sandbox;
mod script;
mod script_log;
mod staging;

pub use attachment::{attach_scene_scripts, script_attachment};
pub use error::{ErrorKind, Phase, ScriptError};
pub use host::{
    build_scene_from_script, build_scene_from_script_with, LogLevel, LogLine, Script, ScriptHost,
    ScriptUpdate,
};
pub use input::Input;
pub use limits::ScriptLimits;
