//! Storage, uniform, staging and read-back buffers, allocated with gpu-allocator and
//! destroyed by value.

use ash::vk;
use gpu_allocator::MemoryLocation;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};

use super::context::Context;
use super::vk_error;
use crate::error::Error;

/// A buffer and its memory.
pub struct Buffer {
    pub buffer: vk::Buffer,
    pub size: u64,
    allocation: Allocation,
}

impl Context {
    /// Creates a buffer of `size` bytes (at least 16) in `location`.
    pub fn create_buffer(
        &mut self,
        name: &str,
        size: u64,
        usage: vk::BufferUsageFlags,
        location: MemoryLocation,
    ) -> Result<Buffer, Error> {
        let size = size.max(16);
        let info = vk::BufferCreateInfo::default()
            .size(size)
            .usage(usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        // SAFETY: a valid create info on a live device.
        let buffer = unsafe { self.device.create_buffer(&info, None) }
            .map_err(vk_error(&format!("creating buffer {name} ({size} bytes)")))?;
        // SAFETY: `buffer` was just created on this device.
        let requirements = unsafe { self.device.get_buffer_memory_requirements(buffer) };
        let allocation = self.allocator.allocate(&AllocationCreateDesc {
            name,
            requirements,
            location,
            linear: true,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        });
        let allocation = match allocation {
            Ok(a) => a,
            Err(e) => {
                // SAFETY: the buffer is unused and has no memory bound.
                unsafe { self.device.destroy_buffer(buffer, None) };
                return Err(Error::Gpu(format!(
                    "allocating {} MiB for buffer {name}: {e}",
                    size.div_ceil(1 << 20)
                )));
            }
        };
        // SAFETY: the allocation satisfies the buffer's requirements and is unbound.
        let bound = unsafe {
            self.device
                .bind_buffer_memory(buffer, allocation.memory(), allocation.offset())
        };
        let result = Buffer {
            buffer,
            size,
            allocation,
        };
        if let Err(e) = bound {
            self.destroy_buffer(result);
            return Err(vk_error(&format!("binding memory of buffer {name}"))(e));
        }
        Ok(result)
    }

    /// A view of the whole of `buffer` as texels of `format`, for a texel-buffer binding.
    pub fn create_texel_view(
        &self,
        buffer: &Buffer,
        format: vk::Format,
    ) -> Result<vk::BufferView, Error> {
        let info = vk::BufferViewCreateInfo::default()
            .buffer(buffer.buffer)
            .format(format)
            .offset(0)
            .range(vk::WHOLE_SIZE);
        // SAFETY: `buffer` is alive, made with texel-buffer usage, and its size (at least
        // 16 bytes, a multiple of the struct sizes) is within maxTexelBufferElements, as
        // `Renderer::check_ranges` checked.
        unsafe { self.device.create_buffer_view(&info, None) }
            .map_err(vk_error("creating a texel-buffer view"))
    }

    /// Destroys a view made by [`Context::create_texel_view`]. The device must be done
    /// with it.
    pub fn destroy_texel_view(&self, view: vk::BufferView) {
        // SAFETY: callers only destroy views after the work using them has completed.
        unsafe { self.device.destroy_buffer_view(view, None) };
    }

    /// Destroys a buffer and frees its memory. The device must be done with it.
    pub fn destroy_buffer(&mut self, buffer: Buffer) {
        // SAFETY: callers only destroy buffers after the work using them has completed.
        unsafe { self.device.destroy_buffer(buffer.buffer, None) };
        // Freeing can only fail for an allocation from another allocator.
        let _ = self.allocator.free(buffer.allocation);
    }
}

impl Buffer {
    /// The mapped bytes of a host-visible buffer.
    pub fn mapped(&self) -> Result<&[u8], Error> {
        self.allocation
            .mapped_slice()
            .ok_or_else(|| Error::Gpu("a read-back buffer is not host visible".into()))
    }

    /// The mapped bytes of a host-visible buffer, writable.
    pub fn mapped_mut(&mut self) -> Result<&mut [u8], Error> {
        self.allocation
            .mapped_slice_mut()
            .ok_or_else(|| Error::Gpu("a buffer the host writes is not host visible".into()))
    }
}
