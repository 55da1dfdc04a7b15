//! Buffers, allocated with gpu-allocator and destroyed by value, and the sets of them a
//! run binds: one buffer a binding, typed by its [`Binding`], and the read-back buffer.

use ash::vk;
use gpu_allocator::MemoryLocation;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};

use super::context::Context;
use super::vk_error;
use crate::abi::{BINDING_COUNT, Binding};
use crate::error::Error;

/// A buffer and its memory.
pub(crate) struct Buffer {
    pub buffer: vk::Buffer,
    pub size: u64,
    allocation: Allocation,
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

impl Context {
    /// Creates a buffer of `size` bytes (at least 16) in `location`.
    pub(super) fn create_buffer(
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
    pub(super) fn create_texel_view(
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
        // `limits::check_ranges` checked.
        unsafe { self.device.create_buffer_view(&info, None) }
            .map_err(vk_error("creating a texel-buffer view"))
    }

    /// Destroys a buffer and frees its memory. The device must be done with it.
    pub(super) fn destroy_buffer(&mut self, buffer: Buffer) {
        // SAFETY: callers only destroy buffers after the work using them has completed.
        unsafe { self.device.destroy_buffer(buffer.buffer, None) };
        // Freeing can only fail for an allocation from another allocator.
        let _ = self.allocator.free(buffer.allocation);
    }

    /// Destroys every buffer and view of `set`. The device must be done with them.
    pub(super) fn destroy_buffer_set(&mut self, set: BufferSet) {
        for (buffer, view) in set.bound.into_iter().flatten() {
            if let Some(view) = view {
                // SAFETY: as for the buffers: the work using the view has completed.
                unsafe { self.device.destroy_buffer_view(view, None) };
            }
            self.destroy_buffer(buffer);
        }
        if let Some((buffer, _)) = set.readback {
            self.destroy_buffer(buffer);
        }
    }
}

/// The buffers one upload made: for each binding it covers, a buffer and (for a texel
/// binding) its view; and a run's read-back buffer with the binding copied into it.
pub(super) struct BufferSet {
    bound: [Option<(Buffer, Option<vk::BufferView>)>; BINDING_COUNT],
    readback: Option<(Buffer, Binding)>,
}

impl Default for BufferSet {
    fn default() -> BufferSet {
        BufferSet {
            bound: [const { None }; BINDING_COUNT],
            readback: None,
        }
    }
}

impl BufferSet {
    /// Keeps `buffer` as the binding's.
    pub fn insert(&mut self, binding: Binding, buffer: Buffer) {
        debug_assert!(
            self.bound[binding as usize].is_none(),
            "{binding:?} uploaded twice"
        );
        self.bound[binding as usize] = Some((buffer, None));
    }

    /// The binding's buffer, writable, where this set has it.
    pub fn get_mut(&mut self, binding: Binding) -> Option<&mut Buffer> {
        self.bound[binding as usize].as_mut().map(|(b, _)| b)
    }

    /// Every buffer of a texel binding without its view yet.
    pub fn texel_buffers_without_views(
        &mut self,
    ) -> impl Iterator<Item = (Binding, &Buffer, &mut Option<vk::BufferView>)> {
        self.bound
            .iter_mut()
            .zip(Binding::ALL)
            .filter_map(|(slot, &binding)| {
                let (buffer, view) = slot.as_mut()?;
                (binding.texel_format().is_some() && view.is_none())
                    .then_some((binding, &*buffer, view))
            })
    }

    /// Keeps `buffer` as the run's read-back buffer, the copy of `from`.
    pub fn set_readback(&mut self, buffer: Buffer, from: Binding) {
        self.readback = Some((buffer, from));
    }

    /// The read-back buffer's bytes, once the run has completed.
    pub fn readback_bytes(&self) -> Result<&[u8], Error> {
        match &self.readback {
            Some((buffer, _)) => buffer.mapped(),
            None => Err(Error::Gpu("the run has no read-back buffer".into())),
        }
    }
}

/// The buffers one run binds: the scene's and the run's own, uploaded together (one set)
/// or apart (a resident scene's, then the trace's).
pub(super) struct BoundBuffers<'a>(pub &'a [&'a BufferSet]);

impl BoundBuffers<'_> {
    fn slot(&self, binding: Binding) -> Result<&(Buffer, Option<vk::BufferView>), Error> {
        self.0
            .iter()
            .find_map(|set| set.bound[binding as usize].as_ref())
            .ok_or_else(|| Error::Gpu(format!("no buffer was uploaded for {binding:?}")))
    }

    /// The binding's buffer.
    pub fn buffer(&self, binding: Binding) -> Result<&Buffer, Error> {
        self.slot(binding).map(|(buffer, _)| buffer)
    }

    /// The binding's texel-buffer view: `None` for a binding read otherwise, an error for
    /// a texel binding without one.
    pub fn view(&self, binding: Binding) -> Result<Option<vk::BufferView>, Error> {
        let (_, view) = self.slot(binding)?;
        match (binding.texel_format(), view) {
            (None, _) => Ok(None),
            (Some(_), Some(view)) => Ok(Some(*view)),
            (Some(_), None) => Err(Error::Gpu(format!("{binding:?} has no texel view"))),
        }
    }

    /// The read-back buffer and the binding it copies.
    pub fn readback(&self) -> Result<(&Buffer, Binding), Error> {
        self.0
            .iter()
            .find_map(|set| set.readback.as_ref())
            .map(|(buffer, from)| (buffer, *from))
            .ok_or_else(|| Error::Gpu("the run has no read-back buffer".into()))
    }
}
