//! Instance, debug messenger and device.

mod counts;
mod debug;
mod device;
mod instance;
mod retire;

pub(crate) use counts::LiveObjects;
pub use counts::{process_cpu_time, resident_bytes, ResourceCounts};
pub use debug::{AllowedMessage, DebugMessage, MessageLog, Severity, ALLOWED};
pub use device::{Device, DeviceDesc};
pub use instance::{Instance, InstanceDesc, Validation};

use crate::error::VkResult;
use std::sync::Arc;

/// Creates an instance and a device in one step: the usual start of a program.
pub fn create_device(instance: &InstanceDesc, device: &DeviceDesc) -> VkResult<Arc<Device>> {
    Device::new(Instance::new(instance)?, device)
}
