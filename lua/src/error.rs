//! Script errors as the host reports them: which file and line, which entity, what happened,
//! and the Lua traceback.

use std::fmt;
use std::path::PathBuf;

/// What went wrong, for a console to colour or filter by.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ErrorKind {
    /// The file could not be read.
    Io,
    /// The file is not valid Lua.
    Syntax,
    /// The script raised an error (its own, or a scene API call it got wrong).
    Runtime,
    /// The script's Lua state reached its memory limit.
    Memory,
    /// The call ran past its instruction budget or time limit.
    Budget,
}

/// When it went wrong.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Phase {
    /// Reading and compiling the file the first time.
    Load,
    /// Running a scene script's top level (it builds the scene).
    Build,
    /// Running an entity script's top level or its `start()`.
    Start,
    /// An `update(dt)`.
    Update,
    /// Reading, compiling or re-running a file that changed on disk.
    Reload,
}

/// One script failure. The script that failed is stopped (an entity script until its file
/// changes); every other script goes on.
#[derive(Clone, Debug, PartialEq)]
pub struct ScriptError {
    /// The script file.
    pub script: PathBuf,
    /// 1-based line in that file, where Lua knows it (memory errors carry none).
    pub line: Option<u32>,
    /// The entity the script instance belongs to (`None` for a scene script).
    pub entity: Option<hecs::Entity>,
    /// When it failed.
    pub phase: Phase,
    /// What kind of failure.
    pub kind: ErrorKind,
    /// The message, without the location prefix.
    pub message: String,
    /// Lua's stack traceback (empty when there was no Lua stack, as for syntax errors).
    pub traceback: String,
}

impl fmt::Display for ScriptError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.script.display())?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
        }
        write!(f, ": {}", self.message)?;
        let phase = match self.phase {
            Phase::Load => "loading",
            Phase::Build => "building the scene",
            Phase::Start => "start",
            Phase::Update => "update",
            Phase::Reload => "reload",
        };
        match self.entity {
            Some(e) => write!(f, " (in {phase}, entity {e:?})"),
            None => write!(f, " (in {phase})"),
        }
    }
}

impl std::error::Error for ScriptError {}

impl ScriptError {
    /// An error about the file itself (unreadable), with no Lua involved.
    pub(crate) fn io(script: PathBuf, phase: Phase, error: &std::io::Error) -> ScriptError {
        ScriptError {
            script,
            line: None,
            entity: None,
            phase,
            kind: ErrorKind::Io,
            message: format!("cannot read the script: {error}"),
            traceback: String::new(),
        }
    }

    /// Converts an mlua error raised while running `chunk` (the chunk name Lua prints for the
    /// file, without the `@`). `budget_spent` says the call was stopped by its budget, which
    /// mlua reports as an ordinary runtime error.
    pub(crate) fn from_lua(
        script: PathBuf,
        chunk: &str,
        phase: Phase,
        error: &mlua::Error,
        budget_spent: bool,
    ) -> ScriptError {
        let (mut message, traceback) = split(error);
        let kind = match error {
            _ if budget_spent => ErrorKind::Budget,
            mlua::Error::SyntaxError { .. } => ErrorKind::Syntax,
            mlua::Error::MemoryError(_) => ErrorKind::Memory,
            _ if message.contains("not enough memory") => ErrorKind::Memory,
            _ => ErrorKind::Runtime,
        };
        let line = strip_location(&mut message, chunk).or_else(|| line_in_traceback(&traceback, chunk));
        ScriptError { script, line, entity: None, phase, kind, message, traceback: script_frames(&traceback) }
    }

    /// The same error attributed to `entity`.
    pub(crate) fn on(mut self, entity: Option<hecs::Entity>) -> ScriptError {
        self.entity = entity;
        self
    }

    /// Writes the error to the log, with its traceback.
    pub(crate) fn log(&self) {
        tracing::error!(target: "coal_lua", kind = ?self.kind, "{self}\n{}", self.traceback);
    }
}

/// The message a script sees for an error raised by the scene API (which mlua hands to Lua as
/// an error object): `chunk:LINE: message`, like Lua's own errors, so scripts can match on it.
pub(crate) fn script_message(error: &mlua::Error, chunk: &str) -> String {
    let (message, traceback) = split(error);
    match line_in_traceback(&traceback, chunk) {
        Some(line) if !message.starts_with(chunk) => format!("{chunk}:{line}: {message}"),
        _ => message,
    }
}

/// Message and traceback of an mlua error, unwrapping the callback layers mlua adds.
fn split(error: &mlua::Error) -> (String, String) {
    match error {
        mlua::Error::CallbackError { traceback, cause } => {
            if let mlua::Error::BadArgument { to: None, pos, cause, .. } = &**cause {
                return (bad_argument(*pos, cause, traceback), traceback.clone());
            }
            let (message, inner) = split(cause);
            // The innermost traceback is the deepest; an outer one only repeats its frames.
            (message, if inner.is_empty() { traceback.clone() } else { inner })
        }
        mlua::Error::WithContext { context, cause } => {
            let (message, traceback) = split(cause);
            (format!("{context}: {message}"), traceback)
        }
        mlua::Error::RuntimeError(text) | mlua::Error::MemoryError(text) => {
            match text.split_once("\nstack traceback:\n") {
                Some((message, traceback)) => (message.to_owned(), traceback.to_owned()),
                None => (text.clone(), String::new()),
            }
        }
        mlua::Error::SyntaxError { message, .. } => (message.clone(), String::new()),
        other => (other.to_string(), String::new()),
    }
}

/// "bad argument #N to 'name': ..." for a scene API function, which mlua leaves unnamed: the
/// name is the one Lua's traceback gives the function, and for a method call (`e:f(x)`) the
/// handle is not counted, as Lua's own libraries do.
fn bad_argument(pos: usize, cause: &mlua::Error, traceback: &str) -> String {
    let called = traceback.lines().find_map(|frame| {
        let rest = frame.trim_start().strip_prefix("[C]: in ")?;
        let (kind, quoted) = rest.split_once(' ')?;
        Some((kind == "method", quoted.trim_matches(|c| c == '\'' || c == '`').to_owned()))
    });
    let (pos, name) = match called {
        Some((true, name)) => (pos.saturating_sub(1), name),
        Some((false, name)) => (pos, name),
        None => (pos, String::from("?")),
    };
    format!("bad argument #{pos} to '{name}': {}", split(cause).0)
}

/// The traceback without the sandbox's own frames (the driver that calls `update`, the entity
/// handle's index function) and the anonymous C frame of the host's call: what is left is the
/// script's.
fn script_frames(traceback: &str) -> String {
    let internal = |frame: &str| {
        let frame = frame.trim_start();
        frame.starts_with("coal sandbox:") || frame.starts_with("coal entity:") || frame == "[C]: in ?"
    };
    traceback.lines().filter(|f| !internal(f)).collect::<Vec<_>>().join("\n")
}

/// Removes a leading `chunk:LINE: ` from `message` and returns the line.
fn strip_location(message: &mut String, chunk: &str) -> Option<u32> {
    let rest = message.strip_prefix(chunk)?.strip_prefix(':')?;
    let digits = rest.bytes().take_while(u8::is_ascii_digit).count();
    let line = rest[..digits].parse().ok()?;
    let after = rest[digits..].strip_prefix(':')?;
    *message = after.trim_start().to_owned();
    Some(line)
}

/// The line of the first traceback frame in `chunk`: where a scene API call that raised the
/// error was made.
fn line_in_traceback(traceback: &str, chunk: &str) -> Option<u32> {
    traceback.lines().find_map(|frame| {
        let rest = frame.trim_start().strip_prefix(chunk)?.strip_prefix(':')?;
        let digits = rest.bytes().take_while(u8::is_ascii_digit).count();
        rest[..digits].parse().ok()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn location_prefix_is_split_off_the_message() {
        let mut m = String::from("spin.lua:12: attempt to index a nil value");
        assert_eq!(strip_location(&mut m, "spin.lua"), Some(12));
        assert_eq!(m, "attempt to index a nil value");
        let mut other = String::from("other.lua:3: x");
        assert_eq!(strip_location(&mut other, "spin.lua"), None);
    }

    #[test]
    fn traceback_gives_the_line_of_the_failing_call() {
        let tb = "\t[C]: in ?\n\t[C]: in function 'set_position'\n\tspin.lua:7: in function 'update'";
        assert_eq!(line_in_traceback(tb, "spin.lua"), Some(7));
    }
}
