//! How the kernels read the scene's arrays: through storage or uniform texel buffers of
//! 32-bit words, a view a binding.

use ash::vk;

use crate::abi::{Binding, TexelFormat};

/// How the kernels read the scene's arrays (the bindings of
/// `abi::BindingKind::Texels`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TexelBuffers {
    /// Storage texel buffers, read by `imageLoad`: on lavapipe every GPU workload runs
    /// faster than through uniform ones (docs/performance.md). The views count against
    /// `maxPerStageDescriptorStorageImages`, of which Vulkan guarantees only four.
    Storage,
    /// Uniform texel buffers, read by `texelFetch`: for devices with fewer storage
    /// image descriptors. They count against `maxPerStageDescriptorSampledImages`, which
    /// Vulkan guarantees to be at least 16.
    Uniform,
}

impl TexelBuffers {
    /// The kind's name in `specula devices`.
    pub fn name(self) -> &'static str {
        match self {
            TexelBuffers::Storage => "storage",
            TexelBuffers::Uniform => "uniform",
        }
    }

    /// The descriptor type of the texel bindings.
    pub fn descriptor_type(self) -> vk::DescriptorType {
        match self {
            TexelBuffers::Storage => vk::DescriptorType::STORAGE_TEXEL_BUFFER,
            TexelBuffers::Uniform => vk::DescriptorType::UNIFORM_TEXEL_BUFFER,
        }
    }

    /// The usage of a buffer bound to a texel binding (and uploaded by a copy).
    pub fn buffer_usage(self) -> vk::BufferUsageFlags {
        let read = match self {
            TexelBuffers::Storage => vk::BufferUsageFlags::STORAGE_TEXEL_BUFFER,
            TexelBuffers::Uniform => vk::BufferUsageFlags::UNIFORM_TEXEL_BUFFER,
        };
        read | vk::BufferUsageFlags::TRANSFER_DST
    }

    /// Which of the two compilations of each kernel reads the arrays this way
    /// (build.rs).
    pub(super) fn spirv_variant(self) -> usize {
        match self {
            TexelBuffers::Storage => 0,
            TexelBuffers::Uniform => 1,
        }
    }
}

/// The Vulkan format of a texel-buffer view.
pub(super) fn vk_format(format: TexelFormat) -> vk::Format {
    match format {
        TexelFormat::Word => vk::Format::R32_UINT,
        TexelFormat::Quad => vk::Format::R32G32B32A32_UINT,
    }
}

/// The number of bindings read through texel buffers.
pub(super) fn texel_binding_count() -> u32 {
    Binding::ALL
        .iter()
        .filter(|b| b.texel_format().is_some())
        .count() as u32
}

/// The formats of every texel binding.
pub(super) fn texel_formats() -> impl Iterator<Item = vk::Format> {
    Binding::ALL
        .iter()
        .filter_map(|b| b.texel_format())
        .map(vk_format)
}
