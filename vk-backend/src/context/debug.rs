//! The debug messenger: records every validation message and counts what fails a run.
//!
//! Every error and every warning fails (performance warnings and synchronization hazards included),
//! except the messages of [`ALLOWED`]: known false positives of the layer or of lavapipe, each with
//! its reason and the upstream report.

use ash::vk;
use std::ffi::{c_void, CStr};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// How serious a validation message is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Severity {
    /// Diagnostic chatter from the loader or layers.
    Verbose,
    /// Informational.
    Info,
    /// Possibly wrong or slow usage.
    Warning,
    /// A violation of the specification.
    Error,
}

/// One message the layer or driver reported.
#[derive(Clone, Debug)]
pub struct DebugMessage {
    /// Its severity.
    pub severity: Severity,
    /// The VUID or message id name (e.g. `VUID-vkCmdDraw-None-02859`, `SYNC-HAZARD-WRITE-AFTER-WRITE`).
    pub id: String,
    /// The full text.
    pub text: String,
}

/// Every message the messenger received, shared with whoever wants to check them.
///
/// Kept in an `Arc` so a test can still read it after the instance that fed it has been destroyed
/// (leaks are reported while the device is destroyed).
#[derive(Debug, Default)]
pub struct MessageLog {
    messages: Mutex<Vec<DebugMessage>>,
    errors: AtomicUsize,
    warnings: AtomicUsize,
    allowed: AtomicUsize,
}

/// A message that does not fail a run, and why.
#[derive(Debug)]
pub struct AllowedMessage {
    /// The message id (VUID or name) it must have.
    pub id: &'static str,
    /// Text its message must contain (narrows the id to the known case).
    pub contains: &'static str,
    /// Why it is not Coal's bug.
    pub reason: &'static str,
    /// The upstream report.
    pub link: &'static str,
}

/// Known false positives of the Khronos layer (1.3.239) or lavapipe (Mesa 22.3.6) on these
/// machines. Keep it short: a message belongs here only with an upstream report saying it is
/// not the application's bug.
pub const ALLOWED: &[AllowedMessage] = &[];

impl AllowedMessage {
    fn matches(&self, message: &DebugMessage) -> bool {
        message.id == self.id && message.text.contains(self.contains)
    }
}

impl MessageLog {
    /// Number of error messages so far.
    pub fn error_count(&self) -> usize {
        self.errors.load(Ordering::Acquire)
    }

    /// Number of warning messages so far, performance warnings included (synchronization hazards
    /// are errors, not warnings).
    pub fn warning_count(&self) -> usize {
        self.warnings.load(Ordering::Acquire)
    }

    /// Messages that fail a run: every error and warning not in [`ALLOWED`].
    pub fn failure_count(&self) -> usize {
        self.error_count() + self.warning_count()
    }

    /// Warnings and errors matched by [`ALLOWED`], not counted as failures.
    pub fn allowed_count(&self) -> usize {
        self.allowed.load(Ordering::Acquire)
    }

    /// The one line a command prints when validation was on, e.g.
    /// `validation: 0 errors, 0 warnings (1 allowed)`: tests read the counts from it.
    pub fn summary(&self) -> String {
        format!(
            "validation: {} errors, {} warnings ({} allowed)",
            self.error_count(),
            self.warning_count(),
            self.allowed_count()
        )
    }

    /// Prints [`MessageLog::summary`] and the first failing messages to stderr; returns the
    /// number of failures.
    pub fn report_to_stderr(&self) -> usize {
        eprintln!("{}", self.summary());
        for m in self.messages().iter().take(5) {
            eprintln!("validation: {:?} [{}] {}", m.severity, m.id, m.text);
        }
        self.failure_count()
    }

    /// A copy of every failing message (warning level or above, not allowed).
    pub fn messages(&self) -> Vec<DebugMessage> {
        self.messages.lock().map(|m| m.clone()).unwrap_or_default()
    }

    /// A copy of the error messages.
    pub fn errors(&self) -> Vec<DebugMessage> {
        self.messages().into_iter().filter(|m| m.severity == Severity::Error).collect()
    }

    fn record(&self, message: DebugMessage) {
        self.record_allowing(message, ALLOWED);
    }

    fn record_allowing(&self, message: DebugMessage, allowed: &[AllowedMessage]) {
        if message.severity >= Severity::Warning && allowed.iter().any(|a| a.matches(&message)) {
            self.allowed.fetch_add(1, Ordering::AcqRel);
            tracing::debug!(target: "vulkan", "allowed: [{}] {}", message.id, message.text);
            return;
        }
        match message.severity {
            Severity::Error => {
                self.errors.fetch_add(1, Ordering::AcqRel);
                tracing::error!(target: "vulkan", "[{}] {}", message.id, message.text);
            }
            Severity::Warning => {
                self.warnings.fetch_add(1, Ordering::AcqRel);
                tracing::warn!(target: "vulkan", "[{}] {}", message.id, message.text);
            }
            Severity::Info => tracing::debug!(target: "vulkan", "[{}] {}", message.id, message.text),
            Severity::Verbose => tracing::trace!(target: "vulkan", "[{}] {}", message.id, message.text),
        }
        if message.severity >= Severity::Warning {
            if let Ok(mut messages) = self.messages.lock() {
                messages.push(message);
            }
        }
    }
}

/// The messenger description: every severity and type goes to [`callback`] with `log` as user data.
pub(crate) fn messenger_info(log: *const MessageLog) -> vk::DebugUtilsMessengerCreateInfoEXT<'static> {
    vk::DebugUtilsMessengerCreateInfoEXT::default()
        .message_severity(
            vk::DebugUtilsMessageSeverityFlagsEXT::VERBOSE
                | vk::DebugUtilsMessageSeverityFlagsEXT::INFO
                | vk::DebugUtilsMessageSeverityFlagsEXT::WARNING
                | vk::DebugUtilsMessageSeverityFlagsEXT::ERROR,
        )
        .message_type(
            vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
        )
        .pfn_user_callback(Some(callback))
        .user_data(log as *mut c_void)
}

unsafe extern "system" fn callback(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user: *mut c_void,
) -> vk::Bool32 {
    // SAFETY: the layer passes a valid callback-data pointer for the duration of the call, and
    // `user` is the `MessageLog` the owning `Instance` keeps alive until after the messenger and
    // the instance are destroyed.
    let (data, log) = unsafe { (&*data, &*(user as *const MessageLog)) };
    let cstr = |p: *const std::ffi::c_char| {
        if p.is_null() {
            String::new()
        } else {
            // SAFETY: non-null strings from the layer are NUL-terminated.
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    let severity = if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR) {
        Severity::Error
    } else if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::WARNING) {
        Severity::Warning
    } else if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::INFO) {
        Severity::Info
    } else {
        Severity::Verbose
    };
    log.record(DebugMessage { severity, id: cstr(data.p_message_id_name), text: cstr(data.p_message) });
    vk::FALSE
}

#[cfg(test)]
mod tests {
    use super::*;

    fn message(severity: Severity, id: &str) -> DebugMessage {
        DebugMessage { severity, id: id.into(), text: "text".into() }
    }

    #[test]
    fn warnings_fail_like_errors_and_info_does_not() {
        let log = MessageLog::default();
        log.record(message(Severity::Info, "info"));
        log.record(message(Severity::Verbose, "verbose"));
        assert_eq!(log.failure_count(), 0);
        log.record(message(Severity::Warning, "SYNC-HAZARD-WRITE-AFTER-WRITE"));
        log.record(message(Severity::Error, "VUID-x"));
        assert_eq!((log.error_count(), log.warning_count(), log.failure_count()), (1, 1, 2));
        assert_eq!(log.messages().len(), 2);
        assert_eq!(log.summary(), "validation: 1 errors, 1 warnings (0 allowed)");
    }

    #[test]
    fn an_allowed_message_is_counted_apart_and_only_for_its_text() {
        let allowed = [AllowedMessage {
            id: "VUID-y",
            contains: "known case",
            reason: "a reason long enough",
            link: "https://example.invalid",
        }];
        let log = MessageLog::default();
        let with =
            |text: &str| DebugMessage { severity: Severity::Error, id: "VUID-y".into(), text: text.into() };
        log.record_allowing(with("the known case"), &allowed);
        assert_eq!((log.failure_count(), log.allowed_count()), (0, 1));
        log.record_allowing(with("another case"), &allowed);
        assert_eq!((log.failure_count(), log.allowed_count()), (1, 1));
    }

    #[test]
    fn every_allowed_message_has_a_reason_and_an_upstream_link() {
        for a in ALLOWED {
            assert!(!a.id.is_empty() && !a.contains.is_empty(), "{a:?}");
            assert!(a.reason.len() > 20 && a.link.starts_with("https://"), "{a:?}");
        }
    }
}
