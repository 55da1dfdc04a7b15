//! Command recording: a render's Gouraud pass and its tiles band by band, a trace's
//! chunks of rays dispatch by dispatch, and the order of a dispatch's workgroups.

use ash::vk;

use super::DeviceInfo;
use super::context::Context;
use super::limits::OutputBands;
use super::sync::barrier;
use crate::abi::{
    Aov, GpuRay, GpuRayHit, GpuRenderPush, GpuTracePush, GpuVertexPush, Query,
    RENDER_WORKGROUP_HEIGHT, RENDER_WORKGROUP_WIDTH, TRACE_PACKET, TRACE_WORKGROUP_SIZE,
    TraceScheme, VERTEX_WORKGROUP_SIZE,
};
use crate::prepare::PreparedScene;

/// Pixels per side of the tile one dispatch covers on a GPU: short enough dispatches for
/// a desktop GPU's watchdog, and far below `maxComputeWorkGroupCount` (65535 workgroups).
pub const TILE_SIZE: u32 = 256;

/// The same on a device that runs on the processor (lavapipe), which has no watchdog:
/// larger, since every dispatch ends with its threads waiting for the slowest; not the
/// whole frame, whose spread rows of workgroups would jump across the frame and its tree.
pub const CPU_TILE_SIZE: u32 = 1024;

/// Rays a refilled invocation of the trace kernel takes at most (32 to 64 of a long
/// list): enough that its lanes rarely wait for one another at the end, few enough that
/// a long list's workgroups reach every core of a large host.
const TRACE_REFILLED_RAYS: u32 = 64;

/// Workgroups in a row of a trace dispatch (one ray or packet an invocation) at most: the
/// rows are spread over the list (`GpuTracePush::group_stride`), the workgroups of a row
/// are consecutive, and long rows keep neighbouring camera rays together...
const TRACE_ROW_GROUPS: u32 = 64;

/// ...but a dispatch keeps at least this many rows where it has the workgroups: short
/// lists, such as shadow rays from a few hits, would otherwise be a few long rows split
/// unevenly between lavapipe's threads.
const TRACE_MIN_ROWS: u32 = 64;

/// Ray chunks are a multiple of this many rays: a multiple of 256 bytes for both the
/// 32-byte rays and the 16-byte hits, the largest minStorageBufferOffsetAlignment allowed.
pub(super) const RAY_CHUNK_ALIGN: u64 = 256;

impl TraceScheme {
    /// The scheme for `rays` on `device`. On lavapipe, which runs invocations as SIMD rows
    /// on a host core (eight lanes with AVX2) and an invocation's vector arithmetic
    /// component by component: packets where most groups of `TRACE_PACKET` consecutive
    /// rays point into one octant (`packets_pay`), since a packet pays once for each
    /// node's texel fetches and for the loop's control; otherwise refilled invocations,
    /// since a row of scattered rays would idle until its slowest lane is done. A GPU
    /// hides its fetches behind other threads, which packets would cost it, and schedules
    /// its own threads, so it keeps one ray an invocation (neither scheme is measured on
    /// one).
    pub fn pick(device: &DeviceInfo, rays: &[GpuRay]) -> TraceScheme {
        if !device.is_cpu() {
            TraceScheme::One
        } else if packets_pay(rays) {
            TraceScheme::Packets
        } else {
            TraceScheme::Refilled
        }
    }

    /// Rays an invocation takes (at most), for the size of a dispatch.
    fn rays_per_invocation(self) -> u32 {
        match self {
            TraceScheme::One => 1,
            TraceScheme::Packets => TRACE_PACKET,
            TraceScheme::Refilled => TRACE_REFILLED_RAYS,
        }
    }
}

/// Whether the trace kernel should walk `rays` in packets of [`TRACE_PACKET`] consecutive
/// rays: when at least half the packets, judged from up to 1024 spread over the list,
/// point into one octant, as neighbouring pixels' camera rays and shadow rays towards one
/// light do. (The kernel still traces a packet whose rays part ways one by one.)
pub fn packets_pay(rays: &[GpuRay]) -> bool {
    let size = TRACE_PACKET as usize;
    let packets = rays.len() / size;
    if packets == 0 {
        return false;
    }
    // The kernel's octant: which components are below zero (-0.0 is not).
    let octant = |r: &GpuRay| r.direction.map(|c| c < 0.0);
    let samples = packets.min(1024);
    let shared = (0..samples)
        .map(|i| &rays[i * packets / samples * size..][..size])
        .filter(|packet| packet.iter().all(|r| octant(r) == octant(&packet[0])))
        .count();
    2 * shared >= samples
}

/// A stride that spreads every contiguous range of a dispatch's `rows` rows of workgroups
/// over all of its work: row `y` does the work of row `y * stride % rows`. The stride is
/// the first one coprime to `rows` from `rows` times the golden ratio's conjugate
/// (0.618...), so the map is a permutation, and the works of any run of consecutive rows
/// lie as evenly spread as the multiples of an irrational number modulo 1 (the
/// three-distance theorem bounds their gaps).
///
/// lavapipe splits a dispatch's workgroups into one contiguous range per thread; in
/// dispatch order, a thread given the top half of a tile of sky idles while another
/// renders the scene below it. The workgroups of a row keep their order, which spares the
/// memory's prefetchers.
pub fn group_stride(rows: u32) -> u32 {
    let gcd = |mut a: u32, mut b: u32| {
        while b != 0 {
            (a, b) = (b, a % b);
        }
        a
    };
    let mut stride = (f64::from(rows) * 0.618_033_988_749_895).round().max(1.0) as u32;
    while gcd(stride, rows) != 1 {
        stride += 1;
    }
    stride
}

/// The rays that the buffers of a trace of `count` rays in chunks of `chunk` hold: `count`
/// in one chunk, else `count` rounded up to [`RAY_CHUNK_ALIGN`], so that the last chunk
/// can be bound whole at an aligned offset before the end.
pub(super) fn padded_rays(count: usize, chunk: usize) -> usize {
    if count <= chunk {
        count
    } else {
        count.next_multiple_of(RAY_CHUNK_ALIGN as usize)
    }
}

/// Records into one command buffer, with the pipeline layout and descriptor set of a run.
pub(super) struct Recorder<'a> {
    pub ctx: &'a Context,
    pub layout: vk::PipelineLayout,
    pub cb: vk::CommandBuffer,
    pub set: vk::DescriptorSet,
}

impl Recorder<'_> {
    /// Binds `pipeline` and the set with the dynamic offsets (output, rays, hits, in
    /// binding order).
    fn bind(&self, pipeline: vk::Pipeline, offsets: [u32; 3]) {
        let device = &self.ctx.device;
        // SAFETY: recording state; the set matches the pipeline layout, and the dynamic
        // offsets keep every range in its buffer.
        unsafe {
            device.cmd_bind_pipeline(self.cb, vk::PipelineBindPoint::COMPUTE, pipeline);
            device.cmd_bind_descriptor_sets(
                self.cb,
                vk::PipelineBindPoint::COMPUTE,
                self.layout,
                0,
                &[self.set],
                &offsets,
            );
        }
    }

    /// Pushes `push` and dispatches `groups` workgroups, one deep: the kernels'
    /// `not_inlined` (shaders/common.glsl) counts on a depth of one.
    fn push_and_dispatch<P: bytemuck::Pod>(&self, push: &P, groups: [u32; 2]) {
        let device = &self.ctx.device;
        // SAFETY: recording state with a compute pipeline bound; the push constants lie
        // within the layout's range (abi::PUSH_CONSTANT_BYTES).
        unsafe {
            device.cmd_push_constants(
                self.cb,
                self.layout,
                vk::ShaderStageFlags::COMPUTE,
                0,
                bytemuck::bytes_of(push),
            );
            device.cmd_dispatch(self.cb, groups[0], groups[1], 1);
        }
    }

    /// The order of a dispatch's `rows` of workgroups: spread by [`group_stride`] on a
    /// device that runs on the processor, whose threads take a dispatch's workgroups in
    /// contiguous ranges; in order elsewhere, where the hardware hands out workgroups as
    /// others finish and neighbouring ones share caches.
    fn group_stride(&self, rows: u32) -> u32 {
        if self.ctx.info.is_cpu() {
            group_stride(rows)
        } else {
            1
        }
    }

    /// The Gouraud pass over every vertex, in dispatches of at most the device's
    /// one-dimensional limit, then a barrier before the render reads its colours.
    pub fn vertex_pass(&self, scene: &PreparedScene, vertex: vk::Pipeline) {
        self.bind(vertex, [0; 3]);
        let slice = self.ctx.dispatch_groups() * VERTEX_WORKGROUP_SIZE;
        let vertex_count = scene.vertices.len() as u32;
        for first in (0..vertex_count).step_by(slice as usize) {
            let count = slice.min(vertex_count - first);
            let push = GpuVertexPush {
                first_vertex: first,
                vertex_count: count,
                _pad: [0; 2],
            };
            self.push_and_dispatch(&push, [count.div_ceil(VERTEX_WORKGROUP_SIZE), 1]);
        }
        barrier(
            &self.ctx.device,
            self.cb,
            (
                vk::PipelineStageFlags::COMPUTE_SHADER,
                vk::AccessFlags::SHADER_WRITE,
            ),
            (
                vk::PipelineStageFlags::COMPUTE_SHADER,
                vk::AccessFlags::SHADER_READ,
            ),
        );
    }

    /// The render kernel for `aov` over the scene's crop, tile by tile, band by band.
    pub fn render(
        &self,
        scene: &PreparedScene,
        bands: &OutputBands,
        kernel: vk::Pipeline,
        aov: Aov,
    ) {
        let crop = scene.crop;
        let size = if self.ctx.info.is_cpu() {
            CPU_TILE_SIZE
        } else {
            TILE_SIZE
        };
        for band in 0..bands.count {
            let first_row = crop.y0 + band * bands.rows;
            let last_row = (first_row + bands.rows).min(crop.y1);
            let output_offset = (band as u64 * bands.band_bytes) as u32;
            self.bind(kernel, [output_offset, 0, 0]);
            for tile_y in (first_row..last_row).step_by(size as usize) {
                for tile_x in (crop.x0..crop.x1).step_by(size as usize) {
                    let (width, height) = (size.min(crop.x1 - tile_x), size.min(last_row - tile_y));
                    let groups = [
                        width.div_ceil(RENDER_WORKGROUP_WIDTH),
                        height.div_ceil(RENDER_WORKGROUP_HEIGHT),
                    ];
                    let push = GpuRenderPush {
                        origin_x: tile_x,
                        origin_y: tile_y,
                        width,
                        height,
                        output_first_pixel: first_row * scene.width(),
                        aov: aov.code(),
                        group_stride: self.group_stride(groups[1]),
                        _pad: 0,
                    };
                    self.push_and_dispatch(&push, groups);
                }
            }
        }
    }

    /// The trace kernel over `ray_count` rays, in chunks of `chunk` rays each bound at its
    /// own offset, in dispatches of at most the device's one-dimensional limit.
    pub fn trace(
        &self,
        kernel: vk::Pipeline,
        (ray_count, chunk): (usize, usize),
        query: Query,
        scheme: TraceScheme,
    ) {
        self.list(
            kernel,
            (ray_count, chunk),
            scheme,
            |first, count, group_stride| GpuTracePush {
                first_ray: first,
                ray_count: count,
                scheme: scheme.code(),
                query: query.code(),
                group_stride,
                _pad: [0; 3],
            },
        );
    }

    /// The layout kernel over `count` elements of the array at `binding`, dispatched as
    /// the trace kernel's one ray an invocation, in one chunk.
    #[cfg(test)]
    pub fn copy_array(&self, kernel: vk::Pipeline, count: usize, binding: crate::abi::Binding) {
        self.list(
            kernel,
            (count, count.max(1)),
            TraceScheme::One,
            |first, count, group_stride| crate::abi::GpuLayoutPush {
                first,
                count,
                binding: binding.code(),
                group_stride,
            },
        );
    }

    /// Dispatches `kernel` over a list of `count` elements in chunks of `chunk` (bound at
    /// the chunk's offset in the ray and hit buffers), each dispatch's push constants made
    /// by `push(first within the chunk, count, group stride)`.
    fn list<P: bytemuck::Pod>(
        &self,
        kernel: vk::Pipeline,
        (count, chunk): (usize, usize),
        scheme: TraceScheme,
        push: impl Fn(u32, u32, u32) -> P,
    ) {
        let per_group = TRACE_WORKGROUP_SIZE * scheme.rays_per_invocation();
        let per_dispatch = (self.ctx.dispatch_groups() * per_group) as usize;
        // Every chunk's bound range is `chunk` rays, and must lie within the buffers: the
        // last, where it would run past their end, is bound that much earlier, and its
        // dispatches skip the rays before it.
        let last_bound = padded_rays(count, chunk).saturating_sub(chunk);
        for chunk_start in (0..count).step_by(chunk) {
            let chunk_len = chunk.min(count - chunk_start);
            let bound = chunk_start.min(last_bound);
            let skip = chunk_start - bound;
            let offsets = [
                0,
                (bound * size_of::<GpuRay>()) as u32,
                (bound * size_of::<GpuRayHit>()) as u32,
            ];
            self.bind(kernel, offsets);
            for first in (0..chunk_len).step_by(per_dispatch) {
                let dispatched = per_dispatch.min(chunk_len - first) as u32;
                let groups = dispatched.div_ceil(per_group);
                // Refilled invocations stride over a one-row dispatch; the others take
                // spread rows of up to TRACE_ROW_GROUPS workgroups.
                let dims = match scheme {
                    TraceScheme::Refilled => [groups, 1],
                    _ => {
                        let row = (groups / TRACE_MIN_ROWS).clamp(1, TRACE_ROW_GROUPS);
                        [row, groups.div_ceil(row)]
                    }
                };
                let stride = self.group_stride(dims[1]);
                self.push_and_dispatch(&push((skip + first) as u32, dispatched, stride), dims);
            }
        }
    }
}
