//! Faults a test can inject into a program built with the `test-hooks` feature (the workspace's
//! tests enable it), to prove that the program survives them. Without the feature every hook is
//! a no-op that the compiler removes.

use crate::context::Device;
use crate::{VkError, VkResult};
use ash::vk;

/// Fails the `n`th call (1-based) when the environment variable `var` is `n`, as a Vulkan call
/// that ran out of device memory would: the error a program must survive while the device is
/// still usable.
pub fn fail_at(var: &str, call: u64) -> VkResult<()> {
    if enabled(var, call) {
        return Err(VkError::Call {
            call: "vkTestInjectedFailure",
            result: vk::Result::ERROR_OUT_OF_DEVICE_MEMORY,
        });
    }
    Ok(())
}

/// Panics on the `n`th call when the environment variable `var` is `n`, or on the first
/// call after the file `PATH` appears when it is `file:PATH`.
pub fn panic_at(var: &str, call: u64) {
    if enabled(var, call) {
        panic!("test hook {var}: injected panic at call {call}");
    }
}

/// Whether the environment variable `var` is set (to anything but `0`).
pub fn flag(var: &str) -> bool {
    cfg!(feature = "test-hooks") && std::env::var(var).is_ok_and(|v| v != "0")
}

/// Whether the environment variable `var` is exactly `name` (a pass, a resource).
pub fn named(var: &str, name: &str) -> bool {
    cfg!(feature = "test-hooks") && std::env::var(var).is_ok_and(|v| v == name)
}

/// When the environment variable `var` is set, creates a buffer, an image and a descriptor set
/// (with its pool and layout) on `device` and never destroys them: the validation layer must
/// report each when the device is destroyed.
pub fn leak_if(var: &str, device: &Device) {
    if flag(var) {
        #[cfg(feature = "test-hooks")]
        device.debug_leak_objects();
    }
    let _ = device;
}

/// When the environment variable `var` is set, sends a performance warning through `device`'s
/// messenger, as the layer would.
pub fn warn_if(var: &str, device: &Device) {
    if flag(var) {
        #[cfg(feature = "test-hooks")]
        device.instance.debug_submit_warning();
    }
    let _ = device;
}

#[cfg(feature = "test-hooks")]
fn enabled(var: &str, call: u64) -> bool {
    let Ok(value) = std::env::var(var) else { return false };
    match value.strip_prefix("file:") {
        Some(path) => std::path::Path::new(path).exists(),
        None => value.trim().parse::<u64>().ok() == Some(call),
    }
}

#[cfg(not(feature = "test-hooks"))]
fn enabled(_var: &str, _call: u64) -> bool {
    false
}
