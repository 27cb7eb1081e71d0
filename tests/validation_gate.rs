//! The suite's validation gate works: a deliberately invalid call is caught and counted, and a
//! clean device leaves no message (leaks included) when it is destroyed.

mod common;

use coal_vk::context::{create_device, DeviceDesc, InstanceDesc, Severity, Validation};

#[test]
fn messenger_catches_an_invalid_call() {
    let device = create_device(
        &InstanceDesc { validation: Validation::Required, surface_extensions: Vec::new() },
        &DeviceDesc::default(),
    )
    .expect("device");
    let log = device.instance.messages();
    assert_eq!(log.error_count(), 0);
    device.debug_make_invalid_call();
    assert!(log.error_count() >= 1, "the layer must report the invalid sampler");
    let errors = log.errors();
    assert!(
        errors.iter().any(|m| m.severity == Severity::Error && m.id.contains("VkSamplerCreateInfo")),
        "expected a VkSamplerCreateInfo VUID, got {errors:?}"
    );
}

#[test]
fn clean_device_shuts_down_without_messages() {
    let device = create_device(
        &InstanceDesc { validation: Validation::Required, surface_extensions: Vec::new() },
        &DeviceDesc::default(),
    )
    .expect("device");
    let log = device.instance.messages();
    drop(device);
    common::assert_clean(&log);
}
