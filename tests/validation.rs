//! The validation layer on demand: off by default in the library, on when
//! asked, and then it catches a deliberately invalid call.

mod common;

use ash::vk;
use trazo::gpu::context::validation_setting;
use trazo::gpu::{Gpu, GpuError, GpuOptions};

fn options(validation: bool) -> GpuOptions {
    GpuOptions {
        validation,
        device: Some(common::device_filter()),
    }
}

/// `vkCreateBuffer` with no usage flags, which the spec forbids
/// (VUID-VkBufferCreateInfo-usage-requiredbitmask); lavapipe itself makes
/// the buffer regardless, so it is destroyed again.
fn create_a_buffer_without_usage(gpu: &Gpu) {
    let info = vk::BufferCreateInfo::default()
        .size(64)
        .usage(vk::BufferUsageFlags::empty());
    // SAFETY: a valid device; the one invalid field is the point, and the
    // driver does not read the usage at creation.
    let buffer = unsafe { gpu.device.create_buffer(&info, None) }.expect("lavapipe makes it");
    // SAFETY: made above, never used.
    unsafe { gpu.device.destroy_buffer(buffer, None) };
}

#[test]
fn with_validation_on_an_invalid_call_is_caught() {
    let gpu = Gpu::with_options(&options(true)).expect("the validation layer is installed");
    assert!(gpu.info.validation && gpu.info.validation_installed);
    let counter = gpu.message_counter();
    assert_eq!(counter.count(), 0);
    create_a_buffer_without_usage(&gpu);
    assert!(counter.count() >= 1, "the layer did not report the call");
}

#[test]
fn with_validation_off_the_layer_is_not_there() {
    let gpu = Gpu::with_options(&options(false)).expect("a device");
    assert!(!gpu.info.validation);
    assert!(gpu.info.validation_installed, "the tests need it installed");
    let counter = gpu.message_counter();
    create_a_buffer_without_usage(&gpu);
    // Nothing watches: the same call goes unreported.
    assert_eq!(counter.count(), 0);
    drop(gpu);
    assert_eq!(counter.count(), 0);
}

#[test]
fn the_default_is_off_and_the_environment_is_read_strictly() {
    assert!(!GpuOptions::default().validation);
    assert!(!validation_setting(None).unwrap());
    for on in ["1", "true", "ON", " yes "] {
        assert!(validation_setting(Some(on)).unwrap(), "{on}");
    }
    for off in ["", "0", "false", "Off", "no"] {
        assert!(!validation_setting(Some(off)).unwrap(), "{off:?}");
    }
    let e = validation_setting(Some("2")).unwrap_err();
    assert!(matches!(e, GpuError::Environment(_)));
    assert!(e.to_string().starts_with("TRAZO_VALIDATION: "), "{e}");
}
