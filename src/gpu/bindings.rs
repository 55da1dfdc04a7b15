//! The descriptor set of [`abi::BINDINGS`](crate::abi::BINDINGS) in Vulkan terms: its
//! layout, a pool and a set for one run, and the set's writes from the run's buffers.

use ash::vk;

use super::buffers::BoundBuffers;
use super::context::Context;
use super::texels::TexelBuffers;
use super::vk_error;
use crate::abi::{BINDINGS, Binding, BindingKind};
use crate::error::Error;

/// The descriptor type of a binding, with the texel bindings as `texels`.
pub(super) fn descriptor_type(binding: Binding, texels: TexelBuffers) -> vk::DescriptorType {
    match binding.abi().kind {
        BindingKind::Uniform { .. } => vk::DescriptorType::UNIFORM_BUFFER,
        BindingKind::Texels { .. } => texels.descriptor_type(),
        BindingKind::Storage { dynamic: true, .. } => vk::DescriptorType::STORAGE_BUFFER_DYNAMIC,
        BindingKind::Storage { dynamic: false, .. } => vk::DescriptorType::STORAGE_BUFFER,
    }
}

/// The range bound at each dynamic binding for a group of dispatches; the dynamic
/// offsets go in binding order (output, rays, hits).
#[derive(Clone, Copy, Debug)]
pub(super) struct DynamicRanges {
    pub output: u64,
    pub rays: u64,
    pub hits: u64,
}

impl DynamicRanges {
    /// Ranges for a run that binds none of the dynamic buffers in full.
    pub const UNUSED: DynamicRanges = DynamicRanges {
        output: 16,
        rays: 16,
        hits: 16,
    };

    fn of(self, binding: Binding) -> u64 {
        match binding {
            Binding::Output => self.output,
            Binding::Rays => self.rays,
            Binding::RayHits => self.hits,
            _ => vk::WHOLE_SIZE,
        }
    }
}

impl Context {
    /// The layout of the one descriptor set, every binding visible to compute.
    pub(super) fn create_set_layout(&self) -> Result<vk::DescriptorSetLayout, Error> {
        let bindings: Vec<_> = BINDINGS
            .iter()
            .map(|abi| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(abi.binding.code())
                    .descriptor_type(descriptor_type(abi.binding, self.texel_buffers))
                    .descriptor_count(1)
                    .stage_flags(vk::ShaderStageFlags::COMPUTE)
            })
            .collect();
        let info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&bindings);
        // SAFETY: a valid create info on a live device; destroyed with the pipelines.
        unsafe { self.device.create_descriptor_set_layout(&info, None) }
            .map_err(vk_error("creating the descriptor set layout"))
    }

    /// A pool with room for one set of the layout, and that set, written with
    /// `buffers` (dynamic bindings with `ranges`). The caller destroys the pool once the
    /// work using the set is done.
    pub(super) fn create_set(
        &self,
        layout: vk::DescriptorSetLayout,
        buffers: &BoundBuffers,
        ranges: DynamicRanges,
    ) -> Result<(vk::DescriptorPool, vk::DescriptorSet), Error> {
        let texels = self.texel_buffers;
        let sizes: Vec<vk::DescriptorPoolSize> = [
            vk::DescriptorType::UNIFORM_BUFFER,
            texels.descriptor_type(),
            vk::DescriptorType::STORAGE_BUFFER,
            vk::DescriptorType::STORAGE_BUFFER_DYNAMIC,
        ]
        .into_iter()
        .map(|ty| vk::DescriptorPoolSize {
            ty,
            descriptor_count: Binding::ALL
                .iter()
                .filter(|&&b| descriptor_type(b, texels) == ty)
                .count() as u32,
        })
        .collect();
        let pool_info = vk::DescriptorPoolCreateInfo::default()
            .max_sets(1)
            .pool_sizes(&sizes);
        // SAFETY: a valid create info; the caller destroys the pool after the work.
        let pool = unsafe { self.device.create_descriptor_pool(&pool_info, None) }
            .map_err(vk_error("creating the descriptor pool"))?;
        let set = self.allocate_set(pool, layout, buffers, ranges);
        match set {
            Ok(set) => Ok((pool, set)),
            Err(e) => {
                self.destroy_pool(pool);
                Err(e)
            }
        }
    }

    fn allocate_set(
        &self,
        pool: vk::DescriptorPool,
        layout: vk::DescriptorSetLayout,
        buffers: &BoundBuffers,
        ranges: DynamicRanges,
    ) -> Result<vk::DescriptorSet, Error> {
        let layouts = [layout];
        let alloc_info = vk::DescriptorSetAllocateInfo::default()
            .descriptor_pool(pool)
            .set_layouts(&layouts);
        // SAFETY: the pool has room for exactly this set.
        let set = unsafe { self.device.allocate_descriptor_sets(&alloc_info) }
            .map_err(vk_error("allocating the descriptor set"))?[0];
        let mut infos = Vec::with_capacity(Binding::ALL.len());
        let mut views = Vec::with_capacity(Binding::ALL.len());
        for &binding in Binding::ALL {
            let buffer = buffers.buffer(binding)?;
            let range = if binding.is_dynamic() {
                ranges.of(binding).min(buffer.size)
            } else {
                vk::WHOLE_SIZE
            };
            infos.push(vk::DescriptorBufferInfo {
                buffer: buffer.buffer,
                offset: 0,
                range,
            });
            views.push(buffers.view(binding)?);
        }
        let writes: Vec<vk::WriteDescriptorSet> = Binding::ALL
            .iter()
            .enumerate()
            .map(|(i, &binding)| {
                let write = vk::WriteDescriptorSet::default()
                    .dst_set(set)
                    .dst_binding(binding.code())
                    .descriptor_type(descriptor_type(binding, self.texel_buffers));
                match &views[i] {
                    Some(view) => write.texel_buffer_view(std::slice::from_ref(view)),
                    None => write.buffer_info(std::slice::from_ref(&infos[i])),
                }
            })
            .collect();
        // SAFETY: every buffer and view in `writes` is alive; the set is not in use.
        unsafe { self.device.update_descriptor_sets(&writes, &[]) };
        Ok(set)
    }

    /// Destroys a pool made by [`Context::create_set`], and its set. The device must be
    /// done with them.
    pub(super) fn destroy_pool(&self, pool: vk::DescriptorPool) {
        // SAFETY: callers destroy the pool only after the work using its set completed.
        unsafe { self.device.destroy_descriptor_pool(pool, None) };
    }
}
