//! Running the `coal` binary from a test, and judging its exit and its validation summary.
//!
//! A run with validation on prints one line, `validation: E errors, W warnings (A allowed)`;
//! every test that runs the binary goes through [`assert_exit`] so that a warning fails it just
//! as an error does.

use std::process::{Command, Output};

/// `coal` with the validation layer required and no display (a test that needs one sets it).
pub fn coal_command() -> Command {
    let mut command = Command::new(env!("CARGO_BIN_EXE_coal"));
    command.env("COAL_VALIDATION", "1").env_remove("DISPLAY").env_remove("WAYLAND_DISPLAY");
    command
}

/// Runs `coal args` as [`coal_command`] does.
pub fn coal(args: &[&str]) -> Output {
    coal_command().args(args).output().expect("run coal")
}

/// The counts of a run's validation summary line: (errors, warnings, allowed).
pub fn validation_counts(o: &Output) -> Option<(usize, usize, usize)> {
    let stderr = String::from_utf8_lossy(&o.stderr);
    let line = stderr.lines().rev().find(|l| l.starts_with("validation: ") && l.contains(" errors, "))?;
    let numbers: Vec<usize> = line
        .split(|c: char| !c.is_ascii_digit())
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().unwrap())
        .collect();
    match numbers[..] {
        [errors, warnings, allowed] => Some((errors, warnings, allowed)),
        _ => panic!("malformed validation summary: {line}"),
    }
}

/// The numbers in the first stdout line of a run that starts with `prefix` (a summary line),
/// in order; panics with the output when there is no such line.
pub fn summary_numbers(o: &Output, prefix: &str) -> Vec<u32> {
    let stdout = String::from_utf8_lossy(&o.stdout);
    let line = stdout
        .lines()
        .find(|l| l.starts_with(prefix))
        .unwrap_or_else(|| panic!("no '{prefix}' line\n{}", output_text(o)));
    line.split(|c: char| !c.is_ascii_digit()).filter(|s| !s.is_empty()).map(|s| s.parse().unwrap()).collect()
}

/// Stdout and stderr of a run, for failure messages.
pub fn output_text(o: &Output) -> String {
    format!(
        "stdout:\n{}\nstderr:\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// Asserts that the run exited with `code` and, where it opened a device, that validation was on
/// and reported nothing (status 3 is the one exit that must come with failures). A run that
/// exits 0 after rendering must print the summary: `device` says whether this one did.
pub fn assert_exit(o: &Output, code: i32, device: bool) {
    assert_eq!(o.status.code(), Some(code), "{}", output_text(o));
    match validation_counts(o) {
        None => assert!(!device, "no validation summary printed\n{}", output_text(o)),
        Some((e, w, _)) if code == 3 => assert!(e + w > 0, "status 3 without failures\n{}", output_text(o)),
        Some((e, w, _)) => assert_eq!((e, w), (0, 0), "validation messages\n{}", output_text(o)),
    }
}

/// [`assert_exit`] for a run that rendered and must exit 0.
pub fn assert_clean_run(o: &Output) {
    assert_exit(o, 0, true);
}
