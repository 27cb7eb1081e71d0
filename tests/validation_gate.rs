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

/// `coal render --validate` with a test hook set in its environment (the hooks exist only in
/// builds with the `test-hooks` feature, which the tests enable).
fn render_with_hook(var: &str, value: &str) -> std::process::Output {
    let out = std::env::temp_dir().join(format!("coal-gate-{var}-{}.png", std::process::id()));
    common::run::coal_command()
        .args(["render", "--validate", "--size", "64x64", "--out", out.to_str().unwrap()])
        .env(var, value)
        .output()
        .expect("run coal")
}

#[test]
fn a_dropped_barrier_fails_the_run_with_a_sync_hazard() {
    // The bloom chain's first pass samples the colour the forward pass wrote.
    let o = render_with_hook("COAL_TEST_DROP_BARRIER", "bloom bright");
    common::run::assert_exit(&o, 3, true);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("SYNC-HAZARD-READ-AFTER-WRITE"), "{stderr}");
}

#[test]
fn leaked_objects_fail_the_run_naming_each() {
    let o = render_with_hook("COAL_TEST_LEAK", "1");
    common::run::assert_exit(&o, 3, true);
    let stderr = String::from_utf8_lossy(&o.stderr);
    for object in ["VkBuffer", "VkImage", "VkDescriptorSet", "VkDescriptorPool"] {
        assert!(
            stderr.contains(&format!("{object} 0x")) && stderr.contains("has not been destroyed"),
            "{object}: {stderr}"
        );
    }
}

#[test]
fn a_warning_fails_the_run_as_an_error_does() {
    let o = render_with_hook("COAL_TEST_WARNING", "1");
    common::run::assert_exit(&o, 3, true);
    assert_eq!(common::run::validation_counts(&o), Some((0, 1, 0)));
    assert!(String::from_utf8_lossy(&o.stderr).contains("COAL-TEST-INJECTED-WARNING"));
}

#[test]
fn without_a_hook_the_same_render_is_clean() {
    // The control for the three above: the same command, nothing injected.
    let o = render_with_hook("COAL_TEST_NOTHING", "1");
    common::run::assert_clean_run(&o);
}
