//! Shared by the GPU tests: a renderer, or a loud skip where there is no Vulkan device
//! (under CI, where lavapipe is installed, a missing device is a failure).

use specula::gpu::{ContextOptions, Renderer};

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
