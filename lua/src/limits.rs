//! How much one script may use: memory per Lua state, work per call.

use std::time::Duration;

/// Limits every script state of a host runs under.
#[derive(Clone, Debug, PartialEq)]
pub struct ScriptLimits {
    /// Bytes one Lua state may allocate; each script file has its own state, so one file's
    /// memory bomb cannot starve another.
    pub memory_bytes: usize,
    /// Lua VM instructions one call (a script's top level, `start`, one entity's `update`) may
    /// run before it is stopped with an error. Work done inside the string and table library
    /// functions is charged to the same budget by input size.
    pub instructions_per_call: u64,
    /// A wall-clock backstop for one call, checked at the same points as the instruction
    /// budget: it catches loops whose single instructions are slow (copying megabyte strings),
    /// which the instruction count underrates. `None`: no time limit (tests use the budget).
    pub time_per_call: Option<Duration>,
}

impl Default for ScriptLimits {
    fn default() -> Self {
        ScriptLimits {
            memory_bytes: 64 << 20,
            // About 20-50 ms of plain Lua on the machines Coal targets: far more than a frame's
            // worth of script, far less than a hang a person would notice.
            instructions_per_call: 10_000_000,
            time_per_call: Some(Duration::from_secs(1)),
        }
    }
}
