//! The Vulkan compute backend: the same prepared arrays as the CPU reference, uploaded and
//! read through texel buffers, and shaded by `shaders/render.comp`. One Vulkan concept a
//! file: the device and its choice, the context, buffers, the descriptor bindings, the
//! pipelines, uploads, command recording, submission, the device's limits, and the
//! renderer that puts them together.
//!
//! All of the crate's `unsafe` lives in this module, in small blocks with a `SAFETY` line.

mod bindings;
mod buffers;
mod commands;
mod context;
mod device;
mod limits;
mod pipeline;
mod renderer;
mod sync;
mod texels;
mod upload;

#[cfg(test)]
mod tests;

#[cfg(test)]
pub(crate) use commands::{CPU_TILE_SIZE, group_stride};
pub use context::{Context, ContextOptions, list_devices, take_validation_messages};
pub use device::{DeviceInfo, DeviceSelector};
#[cfg(test)]
pub(crate) use pipeline::spirv;
pub use renderer::{Renderer, ResidentScene, TraceStats};
pub use texels::TexelBuffers;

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
