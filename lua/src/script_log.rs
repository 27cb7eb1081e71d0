//! What script runs leave behind for the host: the lines they log, and the spawn log that lets
//! a re-run of a scene script reuse the entities the previous run made.

use hecs::Entity;
use std::path::PathBuf;

/// How serious a script log line is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum LogLevel {
    /// `log.debug`.
    Debug,
    /// `log.info` and `print`.
    Info,
    /// `log.warn`.
    Warn,
    /// `log.error`.
    Error,
}

/// One line a script logged, kept for a console (see `ScriptHost::take_log`).
#[derive(Clone, Debug, PartialEq)]
pub struct LogLine {
    /// The script file.
    pub script: PathBuf,
    /// Its level.
    pub level: LogLevel,
    /// The text.
    pub message: String,
}

/// The spawns of a scene script's top level, so a re-run after a reload gives each spawn the
/// entity the previous run made for it: the one of the same name, or for unnamed spawns the
/// next unnamed one in order.
#[derive(Default)]
pub(crate) struct SpawnLog {
    /// What the previous run spawned, in order, and whether this run has reused it.
    pub previous: Vec<(Entity, Option<String>, bool)>,
    /// What this run spawned (or reused), in order.
    pub spawned: Vec<(Entity, Option<String>)>,
}

impl SpawnLog {
    /// The previous run's entity for a spawn named `name`, marked as reused.
    pub fn reuse(&mut self, name: Option<&str>) -> Option<Entity> {
        let slot = self.previous.iter_mut().find(|(_, n, used)| !*used && n.as_deref() == name)?;
        slot.2 = true;
        Some(slot.0)
    }
}
