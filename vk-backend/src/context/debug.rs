//! The debug messenger: records every validation message and counts errors.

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
}

impl MessageLog {
    /// Number of error messages so far.
    pub fn error_count(&self) -> usize {
        self.errors.load(Ordering::Acquire)
    }

    /// Number of warning messages so far (synchronization hazards are errors, not warnings).
    pub fn warning_count(&self) -> usize {
        self.warnings.load(Ordering::Acquire)
    }

    /// A copy of every message at warning level or above.
    pub fn messages(&self) -> Vec<DebugMessage> {
        self.messages.lock().map(|m| m.clone()).unwrap_or_default()
    }

    /// A copy of the error messages.
    pub fn errors(&self) -> Vec<DebugMessage> {
        self.messages().into_iter().filter(|m| m.severity == Severity::Error).collect()
    }

    fn record(&self, message: DebugMessage) {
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
    types: vk::DebugUtilsMessageTypeFlagsEXT,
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
    // Performance warnings are advice, not violations: keep them out of the warning count.
    let severity = if types == vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE && severity == Severity::Warning
    {
        Severity::Info
    } else {
        severity
    };
    log.record(DebugMessage { severity, id: cstr(data.p_message_id_name), text: cstr(data.p_message) });
    vk::FALSE
}
