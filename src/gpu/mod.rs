//! The Vulkan compute backend: the same prepared arrays as the CPU reference, uploaded and
//! read through texel buffers, and shaded by `shaders/render.comp`.
//!
//! All of the crate's `unsafe` lives in this module, in small blocks with a `SAFETY` line.

pub mod buffers;
pub mod context;
pub mod pipeline;
pub mod render;

pub use context::{
    Context, ContextOptions, DeviceInfo, DeviceSelector, list_devices, take_validation_messages,
};
pub use render::{Renderer, ResidentScene};

use ash::vk;

use crate::error::Error;

/// Turns a Vulkan error code into an [`Error::Gpu`] that says what was being done.
pub(crate) fn vk_error(what: &str) -> impl Fn(vk::Result) -> Error + '_ {
    move |result| {
        let meaning = match result {
            vk::Result::ERROR_OUT_OF_DEVICE_MEMORY => "out of device memory",
            vk::Result::ERROR_OUT_OF_HOST_MEMORY => "out of host memory",
            vk::Result::ERROR_DEVICE_LOST => {
                "the device was lost (a driver crash or a GPU timeout)"
            }
            vk::Result::ERROR_INITIALIZATION_FAILED => "initialisation failed",
            vk::Result::ERROR_INCOMPATIBLE_DRIVER => "no compatible Vulkan driver",
            vk::Result::ERROR_LAYER_NOT_PRESENT => "a requested layer is not installed",
            vk::Result::ERROR_EXTENSION_NOT_PRESENT => "a requested extension is not supported",
            _ => "",
        };
        if meaning.is_empty() {
            Error::Gpu(format!("{what}: {result:?}"))
        } else {
            Error::Gpu(format!("{what}: {meaning} ({result:?})"))
        }
    }
}
