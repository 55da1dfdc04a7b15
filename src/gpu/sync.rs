//! Submission and synchronisation: one command buffer recorded, submitted and waited for
//! on a fence; memory barriers between the stages of a run; timestamps around its work.

use ash::vk;

use super::context::Context;
use super::vk_error;
use crate::error::Error;

/// A global memory barrier from `src` (stage, access) to `dst`.
pub(super) fn barrier(
    device: &ash::Device,
    cb: vk::CommandBuffer,
    src: (vk::PipelineStageFlags, vk::AccessFlags),
    dst: (vk::PipelineStageFlags, vk::AccessFlags),
) {
    let barrier = vk::MemoryBarrier::default()
        .src_access_mask(src.1)
        .dst_access_mask(dst.1);
    // SAFETY: recording state; a global memory barrier between the given stages.
    unsafe {
        device.cmd_pipeline_barrier(
            cb,
            src.0,
            dst.0,
            vk::DependencyFlags::empty(),
            &[barrier],
            &[],
            &[],
        )
    };
}

/// Two timestamps around a run's work, where the queue writes them.
pub(super) struct Timestamps {
    pool: Option<vk::QueryPool>,
}

impl Context {
    /// Records one command buffer with `record`, submits it, and waits for it.
    pub(super) fn submit_and_wait(
        &self,
        record: impl FnOnce(&ash::Device, vk::CommandBuffer),
    ) -> Result<(), Error> {
        let device = &self.device;
        let pool_info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(self.queue_family)
            .flags(vk::CommandPoolCreateFlags::TRANSIENT);
        // SAFETY: valid create info; destroyed at the end of this function.
        let pool = unsafe { device.create_command_pool(&pool_info, None) }
            .map_err(vk_error("creating a command pool"))?;
        let result = self.record_and_submit(pool, record);
        // SAFETY: the command buffer has completed; destroying the pool frees it.
        unsafe { device.destroy_command_pool(pool, None) };
        result
    }

    fn record_and_submit(
        &self,
        pool: vk::CommandPool,
        record: impl FnOnce(&ash::Device, vk::CommandBuffer),
    ) -> Result<(), Error> {
        let device = &self.device;
        let alloc = vk::CommandBufferAllocateInfo::default()
            .command_pool(pool)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        // SAFETY: the pool is alive.
        let cb = unsafe { device.allocate_command_buffers(&alloc) }
            .map_err(vk_error("allocating a command buffer"))?[0];
        let begin = vk::CommandBufferBeginInfo::default()
            .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
        // SAFETY: a freshly allocated command buffer.
        unsafe { device.begin_command_buffer(cb, &begin) }
            .map_err(vk_error("beginning a command buffer"))?;
        record(device, cb);
        // SAFETY: the command buffer is in the recording state.
        unsafe { device.end_command_buffer(cb) }.map_err(vk_error("recording commands"))?;
        // SAFETY: valid create info; destroyed below.
        let fence = unsafe { device.create_fence(&vk::FenceCreateInfo::default(), None) }
            .map_err(vk_error("creating a fence"))?;
        let cbs = [cb];
        let submit = vk::SubmitInfo::default().command_buffers(&cbs);
        // SAFETY: the command buffer is executable and the queue belongs to the device.
        let submitted = unsafe { device.queue_submit(self.queue, &[submit], fence) }
            .map_err(vk_error("submitting work"))
            .and_then(|_| {
                // SAFETY: waiting on a fence of this device.
                unsafe { device.wait_for_fences(&[fence], true, u64::MAX) }
                    .map_err(vk_error("waiting for the GPU"))
            });
        // SAFETY: the fence is signalled or was never submitted (on a submit error the
        // queue may still hold it, so wait for idle first).
        unsafe {
            if submitted.is_err() {
                let _ = device.device_wait_idle();
            }
            device.destroy_fence(fence, None);
        }
        submitted
    }

    /// A pair of timestamp queries where the queue supports them, else none.
    pub(super) fn create_timestamps(&self) -> Timestamps {
        let pool = self.timestamps.then(|| {
            let info = vk::QueryPoolCreateInfo::default()
                .query_type(vk::QueryType::TIMESTAMP)
                .query_count(2);
            // SAFETY: a valid create info; destroyed by `destroy_timestamps`.
            unsafe { self.device.create_query_pool(&info, None) }.ok()
        });
        Timestamps {
            pool: pool.flatten(),
        }
    }

    /// Seconds between the two timestamps of a completed submission.
    pub(super) fn elapsed(&self, timestamps: &Timestamps) -> Option<f64> {
        let pool = timestamps.pool?;
        let mut stamps = [0u64; 2];
        // SAFETY: both queries were written by the completed submission.
        unsafe {
            self.device
                .get_query_pool_results(pool, 0, &mut stamps, vk::QueryResultFlags::TYPE_64)
        }
        .ok()?;
        Some(
            stamps[1].saturating_sub(stamps[0]) as f64
                * self.info.timestamp_period_ns as f64
                * 1e-9,
        )
    }

    pub(super) fn destroy_timestamps(&self, timestamps: Timestamps) {
        if let Some(pool) = timestamps.pool {
            // SAFETY: the submission that wrote the queries has completed.
            unsafe { self.device.destroy_query_pool(pool, None) };
        }
    }
}

impl Timestamps {
    /// Resets the queries and writes the first, before the work.
    pub fn start(&self, device: &ash::Device, cb: vk::CommandBuffer) {
        if let Some(pool) = self.pool {
            // SAFETY: recording state; the pool is alive until the fence signals.
            unsafe {
                device.cmd_reset_query_pool(cb, pool, 0, 2);
                device.cmd_write_timestamp(cb, vk::PipelineStageFlags::TOP_OF_PIPE, pool, 0);
            }
        }
    }

    /// Writes the second, after the work.
    pub fn stop(&self, device: &ash::Device, cb: vk::CommandBuffer) {
        if let Some(pool) = self.pool {
            // SAFETY: as in `start`.
            unsafe {
                device.cmd_write_timestamp(cb, vk::PipelineStageFlags::BOTTOM_OF_PIPE, pool, 1)
            };
        }
    }
}
