//! The validation helper really catches messages: a deliberate misuse must be reported, or the
//! "no validation message" checks of every other GPU test would prove nothing.

use crate::common;
use crate::common::strict;

use ash::vk;

#[test]
fn a_deliberate_misuse_is_reported() {
    let Some(gpu) = common::gpu("a_deliberate_misuse_is_reported") else {
        return;
    };
    if !gpu.ctx.validation_enabled() {
        // common::gpu already refuses a missing layer under CI=true or VKRT_REQUIRE_GPU=1; this
        // also catches a layer that is installed but did not come up.
        strict::skip_or_fail(
            "a_deliberate_misuse_is_reported",
            "the validation layer is not enabled",
        );
        return;
    }
    // A zero-sized buffer violates VUID-VkBufferCreateInfo-size-00912.
    let info = vk::BufferCreateInfo::default()
        .size(0)
        .usage(vk::BufferUsageFlags::STORAGE_BUFFER);
    // SAFETY: deliberately invalid; the handle (if any) is destroyed at once.
    unsafe {
        if let Ok(b) = gpu.ctx.device.create_buffer(&info, None) {
            gpu.ctx.device.destroy_buffer(b, None);
        }
    }
    let messages = gpu.ctx.validation_messages();
    assert!(
        messages
            .iter()
            .any(|m| m.contains("00912") || m.contains("size")),
        "not reported: {messages:?}"
    );
    // This test's context is expected to have messages; do not fail on them in Drop.
    std::mem::forget(gpu);
}
