//! What the unit tests share: a GPU renderer or a loud skip where there is no Vulkan
//! device (under CI, where lavapipe is installed, a missing device is a failure), the
//! validation layer's verdict.

use crate::gpu::{ContextOptions, Renderer};

/// A renderer, or `None` after a loud skip message where there is no Vulkan device;
/// under CI a missing device fails the test. `what` names the tests for the message.
pub fn gpu_renderer(options: &ContextOptions, what: &str) -> Option<Renderer> {
    match Renderer::new(options) {
        Ok(r) => Some(r),
        Err(e) if std::env::var_os("CI").is_none() => {
            eprintln!("\n*** SKIPPED: no Vulkan device, {what} not run: {e} ***\n");
            None
        }
        Err(e) => panic!("CI needs a Vulkan device (lavapipe) for {what}: {e}"),
    }
}

/// [`gpu_renderer`] with the Khronos validation layer enabled where it is installed.
pub fn validated_gpu_renderer(what: &str) -> Option<Renderer> {
    let options = ContextOptions {
        validation: true,
        ..ContextOptions::default()
    };
    gpu_renderer(&options, what)
}

/// Fails with the validation layer's messages, if it sent any since the last call;
/// `context` (a scene or case) heads the failure.
pub fn assert_no_validation_messages(context: &str) {
    let messages = crate::gpu::take_validation_messages();
    assert!(
        messages.is_empty(),
        "{context}: validation messages:\n{}",
        messages.join("\n")
    );
}
