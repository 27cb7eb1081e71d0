//! The console's log: lines with a level, from the editor, the engine's `tracing` events and
//! Lua scripts (errors keep their file, line and entity so a click can select the entity).

use hecs::Entity;
use std::sync::{Arc, Mutex};

/// How serious a line is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Level {
    /// Detail.
    Debug,
    /// Normal.
    Info,
    /// Something was refused or fell back.
    Warn,
    /// Something failed.
    Error,
}

impl Level {
    /// Its name in the console.
    pub fn label(self) -> &'static str {
        match self {
            Level::Debug => "debug",
            Level::Info => "info",
            Level::Warn => "warn",
            Level::Error => "error",
        }
    }
}

/// One line.
#[derive(Clone, Debug, PartialEq)]
pub struct LogEntry {
    /// Its level.
    pub level: Level,
    /// The message (with file and line where it has them).
    pub text: String,
    /// The entity it is about (a script error's), selected when clicked.
    pub entity: Option<Entity>,
}

/// Lines kept; the oldest go first.
const KEEP: usize = 2000;

/// The console's lines, plus a queue other threads (the tracing layer) append to.
#[derive(Default)]
pub struct Console {
    entries: Vec<LogEntry>,
    incoming: Arc<Mutex<Vec<LogEntry>>>,
    /// The text filter.
    pub filter: String,
    /// The lowest level shown.
    pub min_level: Option<Level>,
}

impl Console {
    /// Every line, oldest first (after taking what other threads queued).
    pub fn entries(&self) -> &[LogEntry] {
        &self.entries
    }

    /// Moves lines queued by other threads into the log.
    pub fn drain_incoming(&mut self) {
        let queued: Vec<LogEntry> =
            self.incoming.lock().map(|mut q| std::mem::take(&mut *q)).unwrap_or_default();
        for e in queued {
            self.push_entry(e);
        }
    }

    /// The queue a `tracing` layer (or any thread) can append to.
    pub fn sink(&self) -> Arc<Mutex<Vec<LogEntry>>> {
        self.incoming.clone()
    }

    /// Adds a line.
    pub fn push(&mut self, level: Level, text: String, entity: Option<Entity>) {
        self.push_entry(LogEntry { level, text, entity });
    }

    fn push_entry(&mut self, entry: LogEntry) {
        self.entries.push(entry);
        if self.entries.len() > KEEP {
            self.entries.drain(..self.entries.len() - KEEP);
        }
    }

    /// A Lua error: its text names the file and line; the entity is kept for selection.
    pub fn push_script_error(&mut self, e: &coal_lua::ScriptError) {
        self.push(Level::Error, e.to_string(), e.entity);
    }

    /// A line a script logged.
    pub fn push_script_log(&mut self, line: &coal_lua::LogLine) {
        let level = match line.level {
            coal_lua::LogLevel::Debug => Level::Debug,
            coal_lua::LogLevel::Info => Level::Info,
            coal_lua::LogLevel::Warn => Level::Warn,
            coal_lua::LogLevel::Error => Level::Error,
        };
        self.push(level, format!("{}: {}", line.script.display(), line.message), None);
    }

    /// The lines the filter and level let through.
    pub fn visible(&self) -> impl Iterator<Item = &LogEntry> {
        let filter = self.filter.to_lowercase();
        self.entries.iter().filter(move |e| {
            self.min_level.is_none_or(|l| e.level >= l)
                && (filter.is_empty() || e.text.to_lowercase().contains(&filter))
        })
    }
}
