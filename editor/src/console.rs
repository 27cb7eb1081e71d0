//! The console's log: lines with a level, from the editor, the engine's `tracing` events and
//! Lua scripts (errors keep their file, line and entity so a click can select the entity).

use hecs::Entity;
use std::sync::Mutex;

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

/// Lines logged through `tracing` (warnings and errors) wait here for a console to take them;
/// the oldest go once `KEEP` are waiting, so a process without an editor holds little.
fn tracing_queue() -> &'static Mutex<Vec<LogEntry>> {
    static QUEUE: std::sync::OnceLock<Mutex<Vec<LogEntry>>> = std::sync::OnceLock::new();
    QUEUE.get_or_init(|| Mutex::new(Vec::new()))
}

/// A `tracing` layer that sends warnings and errors (the engine's missing textures, dropped
/// triangles, device messages) to the editor's console.
pub struct ConsoleLayer;

impl<S: tracing::Subscriber> tracing_subscriber::Layer<S> for ConsoleLayer {
    fn on_event(&self, event: &tracing::Event<'_>, _ctx: tracing_subscriber::layer::Context<'_, S>) {
        let level = match *event.metadata().level() {
            tracing::Level::ERROR => Level::Error,
            tracing::Level::WARN => Level::Warn,
            _ => return,
        };
        struct Message(String);
        impl tracing::field::Visit for Message {
            fn record_debug(&mut self, field: &tracing::field::Field, value: &dyn std::fmt::Debug) {
                if field.name() == "message" {
                    self.0 = format!("{value:?}");
                } else {
                    self.0 += &format!(" {}={value:?}", field.name());
                }
            }
        }
        let mut message = Message(String::new());
        event.record(&mut message);
        let text = format!("{}: {}", event.metadata().target(), message.0);
        if let Ok(mut queue) = tracing_queue().lock() {
            if queue.len() >= KEEP {
                queue.remove(0);
            }
            queue.push(LogEntry { level, text, entity: None });
        }
    }
}

/// The console's lines.
#[derive(Default)]
pub struct Console {
    entries: Vec<LogEntry>,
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

    /// Moves the lines [`ConsoleLayer`] queued (from any thread) into the log.
    pub fn drain_incoming(&mut self) {
        let queued: Vec<LogEntry> =
            tracing_queue().lock().map(|mut q| std::mem::take(&mut *q)).unwrap_or_default();
        for e in queued {
            self.push_entry(e);
        }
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

#[cfg(test)]
mod tests {
    use super::*;
    use tracing_subscriber::layer::SubscriberExt;

    #[test]
    fn warnings_and_errors_logged_through_tracing_reach_the_console_and_info_does_not() {
        let subscriber = tracing_subscriber::registry().with(ConsoleLayer);
        tracing::subscriber::with_default(subscriber, || {
            tracing::info!("just so you know");
            tracing::warn!(file = "a.png", "texture missing");
            tracing::error!("device lost");
        });
        let mut console = Console::default();
        console.drain_incoming();
        let lines: Vec<_> = console.entries().iter().map(|e| (e.level, e.text.clone())).collect();
        assert_eq!(lines.len(), 2, "{lines:?}");
        assert_eq!(lines[0].0, Level::Warn);
        assert!(lines[0].1.contains("texture missing") && lines[0].1.contains("a.png"), "{lines:?}");
        assert_eq!(lines[1].0, Level::Error);
        console.min_level = Some(Level::Error);
        assert_eq!(console.visible().count(), 1);
        console.min_level = None;
        console.filter = "TEXTURE".into();
        assert_eq!(console.visible().count(), 1, "the filter ignores case");
    }
}
