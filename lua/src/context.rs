//! What a scene API call reaches: the world, the scene's assets and the host's per-frame state,
//! lent to the script states for the length of one host call.
//!
//! The API functions are created once per state and live as long as it, while the world is
//! only borrowed during an update. [`FrameSlot::enter`] publishes a pointer to a [`Frame`]
//! built from those borrows for the duration of a closure and clears it before returning;
//! [`FrameSlot::with`] hands the frame to one API call. Outside `enter` every call fails with
//! an error instead of touching anything.

use crate::input::Input;
use crate::staging::Staging;
use coal_engine::frame::SceneAssets;
use coal_engine::scene::commands::SceneCommands;
use coal_engine::scene::Environment;
use hecs::World;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicPtr, Ordering};

/// The scene as one host call lends it to scripts.
pub(crate) struct Frame<'a> {
    /// Read-only during scripts; writes go through `state.staging` and the command queue.
    pub world: &'a World,
    /// Models and materials scripts load are added here directly: they are new ids, which no
    /// other system can be using yet.
    pub assets: &'a mut SceneAssets,
    /// Ambient light and background (not an entity, so not queued).
    pub environment: &'a mut Environment,
    /// The host's state that outlives frames.
    pub state: &'a mut HostState,
}

/// Time as scripts read it.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Clock {
    /// Seconds since the previous update.
    pub dt: f32,
    /// Seconds of updates so far.
    pub elapsed: f64,
    /// Updates so far.
    pub frame: u64,
}

/// State shared by every script state of a host, kept between frames so its buffers are reused.
#[derive(Default)]
pub(crate) struct HostState {
    /// Component writes of this update, read back by later calls in the same update.
    pub staging: Staging,
    /// Where the staged writes go at the end of the scripts.
    pub commands: SceneCommands,
    /// Time.
    pub clock: Clock,
    /// This frame's input.
    pub input: Input,
    /// Models, materials and textures scripts loaded, by source.
    pub asset_cache: crate::asset_cache::AssetCache,
    /// Script log lines not yet taken by the host's owner.
    pub log: Vec<crate::script_log::LogLine>,
    /// Problems that did not stop a script (missing textures).
    pub warnings: Vec<String>,
    /// A script added models or materials since the host's owner last looked.
    pub assets_changed: bool,
    /// Set while a scene script's top level runs: its spawns are recorded (and, on a re-run,
    /// replayed onto the entities of the previous run).
    pub spawn_log: Option<crate::script_log::SpawnLog>,
}

/// The script file a state runs, for resolving paths and naming log lines.
#[derive(Clone, Debug)]
pub(crate) struct ScriptInfo {
    /// The file.
    pub path: PathBuf,
    /// Its folder: paths in the script are relative to it.
    pub dir: PathBuf,
    /// The name Lua prints in messages and tracebacks.
    pub chunk: String,
}

impl ScriptInfo {
    /// `relative` resolved against the script's folder.
    pub fn resolve(&self, relative: &str) -> PathBuf {
        self.dir.join(Path::new(relative))
    }
}

/// The published [`Frame`], shared by the API functions of every state of one host.
#[derive(Default)]
pub(crate) struct FrameSlot {
    frame: AtomicPtr<Frame<'static>>,
    busy: AtomicBool,
}

impl FrameSlot {
    /// Runs `f` with `frame` published to the API functions.
    pub fn enter<R>(&self, frame: &mut Frame<'_>, f: impl FnOnce() -> R) -> R {
        struct Unpublish<'s>(&'s FrameSlot);
        impl Drop for Unpublish<'_> {
            fn drop(&mut self) {
                self.0.frame.store(std::ptr::null_mut(), Ordering::Release);
            }
        }
        let previous = self.frame.swap((frame as *mut Frame<'_>).cast(), Ordering::AcqRel);
        assert!(previous.is_null(), "FrameSlot::enter is not reentrant");
        // Cleared on unwind too, so a panicking script call never leaves a dangling pointer.
        let _unpublish = Unpublish(self);
        f()
    }

    /// Gives one API call the published frame; an error outside [`FrameSlot::enter`] or when
    /// an API call is already using it (API calls never call back into Lua, so that would be a
    /// bug, and it must not become two `&mut` to one frame).
    pub fn with<R>(&self, f: impl FnOnce(&mut Frame<'_>) -> mlua::Result<R>) -> mlua::Result<R> {
        struct Release<'s>(&'s AtomicBool);
        impl Drop for Release<'_> {
            fn drop(&mut self) {
                self.0.store(false, Ordering::Release);
            }
        }
        if self.busy.swap(true, Ordering::Acquire) {
            return Err(mlua::Error::runtime("the scene API was re-entered"));
        }
        let _release = Release(&self.busy);
        let ptr = self.frame.load(Ordering::Acquire);
        if ptr.is_null() {
            return Err(mlua::Error::runtime("the scene API is only available while the host runs scripts"));
        }
        // SAFETY: a non-null pointer was published by `enter` from a `&mut Frame` that stays
        // borrowed (and its own borrows alive) until `enter` returns and clears it; scripts run
        // synchronously inside `enter` on its thread, and `busy` makes this the only reference
        // made from the pointer at a time. The closure is generic over the frame's lifetime,
        // so it cannot keep any of the borrows.
        let frame = unsafe { &mut *ptr.cast::<Frame<'_>>() };
        f(frame)
    }

    /// Whether a frame is published (API calls would succeed).
    pub fn is_open(&self) -> bool {
        !self.frame.load(Ordering::Acquire).is_null()
    }
}
