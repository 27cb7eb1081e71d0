//! coal-runtime: what the command line's commands and its benchmarks share. It loads the scene
//! a command names (a scene file, one OBJ, a Lua script, or the shipped demo), runs its updates
//! on a thread of their own while the caller renders (frame pipelining), and renders it headless
//! to an image; [`CliError`] is how any of that fails, with the exit status it maps to.
//!
//! It must not parse command lines beyond single values ([`parse_size`]) nor open windows: the
//! `coal` crate owns the commands and the viewer, `coal-bench` the benchmarks, and both depend
//! on this crate, never the other way round.
#![warn(missing_docs)]

pub mod headless;
pub mod pipelining;
pub mod scenes;

use coal_vk::{Validation, VkError};

/// Why a command failed, and the exit status it maps to.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// Bad input: a missing or malformed file, an unwritable output, a bad argument (status 2).
    #[error("{0}")]
    Input(String),
    /// The validation layer reported errors or warnings (status 3).
    #[error("the validation layer reported {0} message(s)")]
    Validation(usize),
    /// `--check-finite` found NaN or infinite values (status 4).
    #[error("pass '{pass}' wrote {count} non-finite value(s)")]
    NotFinite {
        /// The first pass, in execution order, whose output holds a non-finite value.
        pass: String,
        /// How many pixels of that output are affected.
        count: usize,
    },
    /// The device or the window system failed (status 1).
    #[error(transparent)]
    Gpu(#[from] VkError),
}

impl CliError {
    /// The process exit status for this error.
    pub fn exit_code(&self) -> i32 {
        match self {
            CliError::Input(_) | CliError::Gpu(VkError::Unsupported(_)) => 2,
            CliError::Validation(_) => 3,
            CliError::NotFinite { .. } => 4,
            CliError::Gpu(_) => 1,
        }
    }
}

impl From<coal_engine::AssetError> for CliError {
    fn from(e: coal_engine::AssetError) -> Self {
        CliError::Input(e.to_string())
    }
}

/// Prints the validation summary line and the first failing messages; any failure (an error or a
/// warning not in [`coal_vk::context::ALLOWED`]) is [`CliError::Validation`], exit status 3.
pub fn check_validation(messages: &coal_vk::context::MessageLog) -> Result<(), CliError> {
    match messages.report_to_stderr() {
        0 => Ok(()),
        n => Err(CliError::Validation(n)),
    }
}

/// Parses `WxH` (e.g. `256x256`); both sides 1..=16384.
pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(|| format!("size '{s}' is not WIDTHxHEIGHT"))?;
    let parse = |v: &str| {
        v.trim()
            .parse::<u32>()
            .ok()
            .filter(|n| (1..=16384).contains(n))
            .ok_or_else(|| format!("size '{s}': each side must be 1 to 16384"))
    };
    Ok((parse(w)?, parse(h)?))
}

/// The validation policy of a command's `--validate` flag: required when given, otherwise
/// [`Validation::from_env`].
pub fn validation(validate: bool) -> Validation {
    if validate {
        Validation::Required
    } else {
        Validation::from_env()
    }
}
