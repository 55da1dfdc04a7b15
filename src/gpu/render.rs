//! Upload a prepared scene, run the kernels, read the results back with one copy:
//! [`Renderer::render`] (Gouraud pass, then the render kernel tile by tile) and
//! [`Renderer::trace`] (the trace kernel over a list of rays, for the benchmarks).

use std::time::Instant;

use ash::vk;
use bytemuck::Pod;
use glam::Vec3;
use gpu_allocator::MemoryLocation;

use super::buffers::Buffer;
use super::context::{Context, ContextOptions, DeviceInfo};
use super::pipeline::{
    Kernel, Pipelines, Specialization, descriptor_type, is_dynamic, texel_bytes, texel_format,
    uniform_count,
};
use super::vk_error;
use crate::RenderStats;
use crate::error::Error;
use crate::image_io::Image;
use crate::layout::*;
use crate::prepared::PreparedScene;

/// Pixels per side of the tile one dispatch covers on a GPU: short enough dispatches for
/// a desktop GPU's watchdog, and far below `maxComputeWorkGroupCount` (65535 workgroups).
pub const TILE_SIZE: u32 = 256;

/// The same on a device that runs on the processor (lavapipe), which has no watchdog:
/// larger, since every dispatch ends with its threads waiting for the slowest. Renders
/// ran 1.02 to 1.05 times faster than in tiles of 256; whole frames in one dispatch lost
/// 7% on the million triangles, whose spread rows of workgroups then jump across the frame
/// and its tree.
pub const CPU_TILE_SIZE: u32 = 1024;

/// Workgroups a one-dimensional dispatch covers at most: Vulkan's guaranteed minimum of
/// `maxComputeWorkGroupCount[0]`.
const MAX_DISPATCH_GROUPS: u32 = 65535;

/// Workgroups in a row of a trace dispatch (one ray or packet an invocation) at most: the
/// rows are spread over the list (`GpuTile::group_stride`), the workgroups of a row are
/// consecutive. Long rows keep neighbouring camera rays together (the million triangles'
/// camera rays 1.04 to 1.09 times faster in rows of up to 64 than of 16)...
const TRACE_ROW_GROUPS: u32 = 64;

/// ...but a dispatch keeps at least this many rows where it has the workgroups: short
/// lists, such as shadow rays from a few hits, in a few long rows split unevenly between
/// lavapipe's threads (the Duck's shadow rays 0.82 times as fast in rows of 64 as of 16).
const TRACE_MIN_ROWS: u32 = 64;

/// Bytes of one output pixel (linear RGBA, f32).
const PIXEL_BYTES: u64 = 16;
/// Output bands are a multiple of this many rows: 16 rows of 16-byte pixels are a multiple
/// of 256 bytes whatever the width.
const BAND_ALIGN_ROWS: u32 = 16;
/// Ray chunks are a multiple of this many rays: a multiple of 256 bytes for both the
/// 32-byte rays and the 16-byte hits, the largest minStorageBufferOffsetAlignment allowed.
const RAY_CHUNK_ALIGN: u64 = 256;

/// Tag of the staging buffer in [`SceneBuffers`] (the others are tagged by binding).
const TAG_STAGING: u32 = 100;
/// Tag of the host-visible read-back buffer.
const TAG_READBACK: u32 = 101;

/// Device and wall time of one trace.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TraceStats {
    /// Upload, dispatch and read-back.
    pub wall_seconds: f64,
    /// From timestamp queries around the dispatches, where the queue supports them.
    pub gpu_seconds: Option<f64>,
    /// How the kernel handed the rays to its invocations ([`TraceScheme::pick`]).
    pub scheme: TraceScheme,
}

/// How the trace kernel hands a list of rays to its invocations (the kernel reads it from
/// `GpuTile::origin_y`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum TraceScheme {
    /// One ray an invocation.
    #[default]
    One,
    /// [`TRACE_PACKET`] consecutive rays an invocation, walking the tree together where
    /// they point into one octant, else one by one.
    Packets,
    /// Rays `i`, `i + n`, `i + 2n`, ... for invocation `i` of `n`, each taken as soon as
    /// the last is done, at most [`TRACE_REFILLED_RAYS`] an invocation.
    Refilled,
}

impl TraceScheme {
    /// The scheme for `rays` on `device`. On lavapipe, which runs invocations as SIMD rows
    /// on a host core (eight lanes with AVX2) and an invocation's vector arithmetic
    /// component by component: packets where most groups of [`TRACE_PACKET`] consecutive rays point
    /// into one octant ([`packets_pay`]), since a packet pays once for each node's texel
    /// fetches and for the loop's control; otherwise refilled invocations, since a row of
    /// scattered rays would idle until its slowest lane is done. A GPU hides its fetches
    /// behind other threads, which packets would cost it, and schedules its own threads,
    /// so it keeps one ray an invocation (neither scheme is measured on one).
    pub fn pick(device: &DeviceInfo, rays: &[GpuRay]) -> TraceScheme {
        if !device.is_cpu() {
            TraceScheme::One
        } else if packets_pay(rays) {
            TraceScheme::Packets
        } else {
            TraceScheme::Refilled
        }
    }

    /// The kernel's code for it (`GpuTile::origin_y`).
    fn code(self) -> u32 {
        match self {
            TraceScheme::One => 1,
            TraceScheme::Packets => TRACE_PACKET,
            TraceScheme::Refilled => TRACE_REFILLED,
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

/// The GPU backend: a Vulkan context and pipelines for the last stack size used.
pub struct Renderer {
    pipelines: Option<Pipelines>,
    context: Context,
}

/// The buffers of one run, tagged by binding number (or `TAG_*`).
#[derive(Default)]
struct SceneBuffers {
    buffers: Vec<(u32, Buffer)>,
    /// The texel-buffer views of the bindings read through one ([`texel_format`]).
    views: Vec<(u32, vk::BufferView)>,
    /// The binding whose buffer the read-back copy reads.
    readback_from: u32,
}

impl SceneBuffers {
    fn find(&self, tag: u32) -> Option<&Buffer> {
        self.buffers.iter().find(|(t, _)| *t == tag).map(|(_, b)| b)
    }

    fn get(&self, tag: u32) -> &Buffer {
        // `upload` creates every tag before any lookup; a miss is a bug in this file.
        self.find(tag).expect("buffer created by upload")
    }
}

/// The buffers one run binds: the scene's and the run's own, uploaded together (one
/// part) or apart (a [`ResidentScene`]'s, then the trace's).
struct Bound<'a>(&'a [&'a SceneBuffers]);

impl Bound<'_> {
    fn get(&self, tag: u32) -> &Buffer {
        // Every tag is uploaded in one of the parts; a miss is a bug in this file.
        self.0
            .iter()
            .find_map(|part| part.find(tag))
            .expect("buffer created by upload")
    }

    fn view(&self, binding: u32) -> Option<&vk::BufferView> {
        self.0.iter().find_map(|part| {
            part.views
                .iter()
                .find(|(b, _)| *b == binding)
                .map(|(_, view)| view)
        })
    }

    /// The binding the read-back copies: the one of the part with the read-back buffer.
    fn readback_from(&self) -> u32 {
        self.0
            .iter()
            .find(|part| part.find(TAG_READBACK).is_some())
            .map_or(BINDING_OUTPUT, |part| part.readback_from)
    }
}

/// What one run uploads and reads back beside the scene.
struct RunBuffers<'a> {
    /// Bytes of the output image buffer (16 when unused).
    output_bytes: u64,
    /// Rays for the trace kernel (empty for renders), and the rays their buffer holds,
    /// zeros after them ([`padded_rays`]).
    rays: (&'a [GpuRay], usize),
    /// Bytes of the ray-hit buffer, where the layout kernel writes too (16 when unused).
    hits_bytes: u64,
    /// Which buffer the read-back copies, and how many bytes.
    readback_from: u32,
    readback_bytes: u64,
}

/// Ranges bound at each dynamic binding for one group of dispatches.
#[derive(Clone, Copy)]
struct DynamicRanges {
    output: u64,
    rays: u64,
    hits: u64,
}

impl Renderer {
    pub fn new(options: &ContextOptions) -> Result<Renderer, Error> {
        Ok(Renderer {
            pipelines: None,
            context: Context::new(options)?,
        })
    }

    /// The renderer `auto` uses: one on the preferred device when that device is hardware,
    /// `None` when it runs on the processor (lavapipe), where the CPU backend is faster on
    /// the same cores. An error when no device can be used.
    pub fn for_auto(options: &ContextOptions) -> Result<Option<Renderer>, Error> {
        let renderer = Renderer::new(options)?;
        Ok((!renderer.context().info.is_cpu()).then_some(renderer))
    }

    pub fn context(&self) -> &Context {
        &self.context
    }

    /// Renders `scene`; the stats carry wall time (upload, dispatch and read-back) and
    /// device time from timestamp queries.
    pub fn render(&mut self, scene: &PreparedScene) -> Result<(Image, RenderStats), Error> {
        self.render_aov(scene, AOV_COLOR)
    }

    /// Renders one of the `AOV_*` outputs of `scene` (`AOV_COLOR` is the image).
    pub fn render_aov(
        &mut self,
        scene: &PreparedScene,
        aov: u32,
    ) -> Result<(Image, RenderStats), Error> {
        let mut images = self.render_aovs(scene, &[aov])?;
        Ok(images.remove(0))
    }

    /// Renders several `AOV_*` outputs of `scene` in order, uploading the scene once. The
    /// first output's wall time includes the upload.
    pub fn render_aovs(
        &mut self,
        scene: &PreparedScene,
        aovs: &[u32],
    ) -> Result<Vec<(Image, RenderStats)>, Error> {
        let start = Instant::now();
        self.check_ranges(scene)?;
        let bands = OutputBands::new(scene, &self.context)?;
        self.check_memory(scene, bands.buffer_bytes)?;
        let kernels: Vec<Kernel> = aovs
            .iter()
            .flat_map(|&aov| {
                let vertex = needs_vertex_pass(scene, aov).then_some(Kernel::Vertex);
                std::iter::once(render_kernel(aov)).chain(vertex)
            })
            .collect();
        self.ensure_pipelines(scene, &kernels)?;
        // The crop's rows are rendered and read back whole; the columns are cut out here.
        let image_bytes = crop_rows_bytes(scene);
        let buffers = self.upload(
            Some(scene),
            Some(&RunBuffers {
                output_bytes: bands.buffer_bytes,
                rays: (&[], 0),
                hits_bytes: 16,
                readback_from: BINDING_OUTPUT,
                readback_bytes: image_bytes,
            }),
        )?;
        let mut since = start;
        let images = aovs
            .iter()
            .map(|&aov| {
                let image = self.render_uploaded(scene, &bands, &buffers, aov, since);
                since = Instant::now();
                image
            })
            .collect();
        self.destroy_scene_buffers(buffers);
        images
    }

    /// One output of a scene already uploaded in `buffers`; the wall time counts from
    /// `start`.
    fn render_uploaded(
        &self,
        scene: &PreparedScene,
        bands: &OutputBands,
        buffers: &SceneBuffers,
        aov: u32,
        start: Instant,
    ) -> Result<(Image, RenderStats), Error> {
        let crop = scene.crop;
        let image_bytes = crop_rows_bytes(scene);
        let ranges = DynamicRanges {
            output: bands.band_bytes,
            rays: 16,
            hits: 16,
        };
        let pipelines = self.pipelines()?;
        let kernel = pipelines.kernel(render_kernel(aov))?;
        let vertex = needs_vertex_pass(scene, aov)
            .then(|| pipelines.kernel(Kernel::Vertex))
            .transpose()?;
        let gpu_seconds = self.run(&[buffers], ranges, |r, cb, set| {
            r.record_render(scene, bands, (kernel, vertex), aov, cb, set)
        })?;
        let mapped = buffers.get(TAG_READBACK).mapped()?;
        let floats: &[[f32; 4]] = bytemuck::cast_slice(&mapped[..image_bytes as usize]);
        let pixels = floats
            .chunks_exact(scene.width() as usize)
            .flat_map(|row| &row[crop.x0 as usize..crop.x1 as usize])
            .map(|p| Vec3::new(p[0], p[1], p[2]))
            .collect();
        let image = Image {
            width: crop.width(),
            height: crop.height(),
            pixels,
        };
        let stats = RenderStats {
            seconds: start.elapsed().as_secs_f64(),
            gpu_seconds,
            primary_rays: crop.width() as u64 * crop.height() as u64 * scene.frame.spp as u64,
        };
        Ok((image, stats))
    }

    /// Traces `rays` through `scene` with the trace kernel: closest hit (`TRACE_CLOSEST`)
    /// or any hit (`TRACE_ANY`). One hit per ray, in order, in the scheme
    /// [`TraceScheme::pick`] picks for the device and the rays.
    pub fn trace(
        &mut self,
        scene: &PreparedScene,
        rays: &[GpuRay],
        mode: u32,
    ) -> Result<(Vec<GpuRayHit>, TraceStats), Error> {
        let scheme = TraceScheme::pick(&self.context.info, rays);
        self.trace_in(scene, rays, mode, scheme)
    }

    /// [`Renderer::trace`] in the given scheme, whatever the device and the rays: every
    /// scheme finds the same hits on every device, only at another speed.
    pub fn trace_in(
        &mut self,
        scene: &PreparedScene,
        rays: &[GpuRay],
        mode: u32,
        scheme: TraceScheme,
    ) -> Result<(Vec<GpuRayHit>, TraceStats), Error> {
        let start = Instant::now();
        let (hits, stats) = self.resident(scene)?.trace_in(rays, mode, scheme)?;
        Ok((
            hits,
            TraceStats {
                wall_seconds: start.elapsed().as_secs_f64(),
                ..stats
            },
        ))
    }

    /// Uploads `scene` for the trace kernel and keeps it on the device until the
    /// returned [`ResidentScene`] is dropped: for a caller tracing batch after batch,
    /// each then uploads only its rays.
    pub fn resident<'r, 's>(
        &'r mut self,
        scene: &'s PreparedScene,
    ) -> Result<ResidentScene<'r, 's>, Error> {
        self.check_ranges(scene)?;
        self.check_memory(scene, 16)?;
        self.ensure_pipelines(scene, &[Kernel::Trace])?;
        let buffers = self.upload(Some(scene), None)?;
        Ok(ResidentScene {
            renderer: self,
            scene,
            buffers: Some(buffers),
        })
    }

    /// The scene's array at `binding` (one of [`texel_format`]'s) as the kernels read it:
    /// each element copied through its `load_*` function in shaders/common.glsl by the
    /// layout kernel, and read back. For the tests, which compare it with the array's
    /// bytes; renders never run the layout kernel.
    pub fn copy_through_loaders(
        &mut self,
        scene: &PreparedScene,
        binding: u32,
    ) -> Result<Vec<u8>, Error> {
        let array = scene_arrays(scene)
            .into_iter()
            .find(|a| a.binding == binding && texel_format(binding).is_some());
        let Some(SceneArray {
            bytes,
            element_bytes,
            ..
        }) = array
        else {
            return Err(Error::Gpu(format!(
                "binding {binding} is no array read through a texel buffer"
            )));
        };
        let count = bytes.len() / element_bytes;
        let copy_bytes = (count * element_bytes) as u64;
        self.check_ranges(scene)?;
        self.check_memory(scene, copy_bytes)?;
        let limit = self.context.info.max_storage_buffer_range as u64;
        if copy_bytes > limit {
            return Err(Error::Gpu(format!(
                "the {} copy needs {}, more than maxStorageBufferRange ({})",
                binding_name(binding),
                human_bytes(copy_bytes),
                human_bytes(limit)
            )));
        }
        self.ensure_pipelines(scene, &[Kernel::Layout])?;
        let buffers = self.upload(
            Some(scene),
            Some(&RunBuffers {
                output_bytes: 16,
                rays: (&[], 0),
                hits_bytes: copy_bytes,
                readback_from: BINDING_RAY_HITS,
                readback_bytes: copy_bytes,
            }),
        )?;
        let ranges = DynamicRanges {
            output: 16,
            rays: 16,
            hits: copy_bytes.max(16),
        };
        // Dispatched as the trace kernel is, in one chunk, the binding in place of the mode,
        // an element for each invocation.
        let copied = self
            .pipelines()
            .and_then(|p| p.kernel(Kernel::Layout))
            .and_then(|kernel| {
                self.run(&[&buffers], ranges, |r, cb, set| {
                    r.record_trace(
                        kernel,
                        count,
                        count.max(1),
                        (binding, TraceScheme::One),
                        cb,
                        set,
                    )
                })
            })
            .and_then(|_| Ok(buffers.get(TAG_READBACK).mapped()?[..copy_bytes as usize].to_vec()));
        self.destroy_scene_buffers(buffers);
        copied
    }

    /// Bytes of device memory a render of the scene allocates: the scene's buffers and
    /// the output rows of its crop (a tile needs only its own rows). An image too large
    /// for one storage buffer is bound in bands of rows, and its output is rounded up to
    /// whole bands on top of this.
    pub fn device_bytes(scene: &PreparedScene) -> u64 {
        Renderer::scene_device_bytes(scene) + crop_rows_bytes(scene)
    }

    /// Bytes of device memory every run on the scene allocates besides its output: the
    /// scene's arrays, the frame and the Gouraud pass's vertex colours.
    fn scene_device_bytes(scene: &PreparedScene) -> u64 {
        Renderer::scene_buffer_bytes(scene)
            + size_of::<GpuFrame>() as u64
            + size_of::<GpuAnalytic>() as u64
            + vertex_colors_bytes(scene)
    }

    /// Bytes of the scene's arrays on the device (BVH, triangles, vertices,
    /// materials, lights, textures...), without the frame buffers.
    pub fn scene_buffer_bytes(scene: &PreparedScene) -> u64 {
        scene_arrays(scene)
            .iter()
            .map(|a| a.bytes.len().max(16) as u64)
            .sum()
    }

    fn pipelines(&self) -> Result<&Pipelines, Error> {
        self.pipelines
            .as_ref()
            .ok_or_else(|| Error::Gpu("no pipelines".into()))
    }

    /// Layouts for the scene's [`Specialization`] and the pipelines of `kernels`.
    fn ensure_pipelines(&mut self, scene: &PreparedScene, kernels: &[Kernel]) -> Result<(), Error> {
        let specialization = Specialization::for_scene(scene);
        if self.pipelines.as_ref().map(|p| p.specialization) != Some(specialization) {
            if let Some(old) = self.pipelines.take() {
                self.context.destroy_pipelines(old);
            }
            self.pipelines = Some(self.context.create_pipelines(specialization)?);
        }
        if let Some(pipelines) = self.pipelines.as_mut() {
            for &kernel in kernels {
                self.context.create_kernel(pipelines, kernel)?;
            }
        }
        Ok(())
    }

    /// Refuses a scene with an array over `maxTexelBufferElements` (the arrays read
    /// through texel buffers) or `maxStorageBufferRange` (the others), naming it.
    fn check_ranges(&self, scene: &PreparedScene) -> Result<(), Error> {
        let info = &self.context.info;
        if scene.wide_nodes.is_empty() && !scene.triangles.is_empty() {
            return Err(Error::Gpu(
                "the scene was prepared for the CPU only (RenderOptions::cpu_only), without the GPU's tree".into(),
            ));
        }
        let limit = info.max_storage_buffer_range as u64;
        let mut arrays: Vec<(u32, u64)> = scene_arrays(scene)
            .iter()
            .map(|a| (a.binding, a.bytes.len() as u64))
            .collect();
        arrays.push((BINDING_VERTEX_COLORS, vertex_colors_bytes(scene)));
        for (binding, bytes) in arrays {
            let name = binding_name(binding);
            if let Some(format) = texel_format(binding) {
                let texels = bytes.div_ceil(texel_bytes(format));
                let texel_limit = info.max_texel_buffer_elements as u64;
                if texels > texel_limit {
                    return Err(Error::Gpu(format!(
                        "the scene is too large for {}: its {name} buffer needs {texels} texels ({}), the device allows {texel_limit} per texel buffer (maxTexelBufferElements); use --backend cpu",
                        info.name,
                        human_bytes(bytes)
                    )));
                }
            } else if bytes > limit {
                return Err(Error::Gpu(format!(
                    "the scene is too large for {}: its {name} buffer needs {}, the device allows {} per storage buffer (maxStorageBufferRange); use --backend cpu",
                    info.name,
                    human_bytes(bytes),
                    human_bytes(limit)
                )));
            }
        }
        Ok(())
    }

    /// Refuses, before anything is allocated, a run whose buffers would not fit the
    /// device's memory: the scene's, and `run_bytes` more for the run's own (output, rays,
    /// hits).
    fn check_memory(&self, scene: &PreparedScene, run_bytes: u64) -> Result<(), Error> {
        let needed = Renderer::scene_device_bytes(scene) + run_bytes;
        let available = self.context.info.device_local_bytes;
        if available > 0 && needed > available {
            return Err(Error::Gpu(format!(
                "the scene is too large for {}: its buffers need {}, the device has {} of device-local memory; use --backend cpu",
                self.context.info.name,
                human_bytes(needed),
                human_bytes(available)
            )));
        }
        Ok(())
    }

    /// Uploads the scene's arrays, the run's buffers, or both (a one-shot render or trace)
    /// into one set of buffers.
    fn upload(
        &mut self,
        scene: Option<&PreparedScene>,
        run: Option<&RunBuffers>,
    ) -> Result<SceneBuffers, Error> {
        let mut made = SceneBuffers::default();
        let result = self.try_upload(scene, run, &mut made);
        if let Some(index) = made.buffers.iter().position(|(t, _)| *t == TAG_STAGING) {
            let (_, staging) = made.buffers.swap_remove(index);
            self.context.destroy_buffer(staging);
        }
        match result {
            Ok(()) => Ok(made),
            Err(e) => {
                self.destroy_scene_buffers(made);
                Err(e)
            }
        }
    }

    fn try_upload(
        &mut self,
        scene: Option<&PreparedScene>,
        run: Option<&RunBuffers>,
        made: &mut SceneBuffers,
    ) -> Result<(), Error> {
        let ctx = &mut self.context;
        let texel_usage = ctx.texel_buffers.buffer_usage();
        let storage_usage =
            vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::TRANSFER_DST;
        let uniform_usage =
            vk::BufferUsageFlags::UNIFORM_BUFFER | vk::BufferUsageFlags::TRANSFER_DST;
        let device_usage = vk::BufferUsageFlags::STORAGE_BUFFER;
        let read_back_usage = device_usage | vk::BufferUsageFlags::TRANSFER_SRC;
        let mut uploads: Vec<(u32, Bytes<'_>, vk::BufferUsageFlags)> = Vec::new();
        // Buffers the device alone writes and reads.
        let mut device_only: Vec<(u32, u64, vk::BufferUsageFlags)> = Vec::new();
        let analytic = scene.map(analytic_block);
        if let (Some(scene), Some(analytic)) = (scene, &analytic) {
            uploads.extend(scene_arrays(scene).into_iter().map(
                |SceneArray {
                     binding: b, bytes, ..
                 }| {
                    let usage = match texel_format(b) {
                        Some(_) => texel_usage,
                        None => storage_usage,
                    };
                    (b, bytes, usage)
                },
            ));
            uploads.push((
                BINDING_ANALYTIC,
                Bytes::Slice(bytemuck::bytes_of(analytic)),
                uniform_usage,
            ));
            uploads.push((
                BINDING_FRAME,
                Bytes::Slice(bytemuck::bytes_of(&scene.frame)),
                uniform_usage,
            ));
            device_only.push((
                BINDING_VERTEX_COLORS,
                vertex_colors_bytes(scene),
                device_usage,
            ));
        }
        if let Some(run) = run {
            uploads.push((
                BINDING_RAYS,
                Bytes::Padded(as_bytes(run.rays.0), run.rays.1 * size_of::<GpuRay>()),
                storage_usage,
            ));
            device_only.push((BINDING_OUTPUT, run.output_bytes, read_back_usage));
            device_only.push((BINDING_RAY_HITS, run.hits_bytes, read_back_usage));
        }
        if ctx.uploads_in_place() {
            // Written in place; the submission of the first dispatch makes host writes
            // to this (coherent) memory visible to the device.
            for &(binding, bytes, usage) in &uploads {
                let buffer = ctx.create_buffer(
                    binding_name(binding),
                    bytes.len() as u64,
                    usage,
                    MemoryLocation::CpuToGpu,
                )?;
                // Kept before it is written, so that a failure below still frees it.
                made.buffers.push((binding, buffer));
                if let Some((_, buffer)) = made.buffers.last_mut() {
                    bytes.write_to(&mut buffer.mapped_mut()?[..bytes.len()]);
                }
            }
        } else {
            upload_staged(ctx, &uploads, made)?;
        }
        for (binding, bytes, usage) in device_only {
            let buffer =
                ctx.create_buffer(binding_name(binding), bytes, usage, MemoryLocation::GpuOnly)?;
            made.buffers.push((binding, buffer));
        }
        if let Some(run) = run {
            let readback = ctx.create_buffer(
                "read-back",
                run.readback_bytes,
                vk::BufferUsageFlags::TRANSFER_DST,
                MemoryLocation::GpuToCpu,
            )?;
            made.buffers.push((TAG_READBACK, readback));
            made.readback_from = run.readback_from;
        }
        for (binding, buffer) in &made.buffers {
            if let Some(format) = texel_format(*binding) {
                let view = ctx.create_texel_view(buffer, format)?;
                made.views.push((*binding, view));
            }
        }
        Ok(())
    }

    fn destroy_scene_buffers(&mut self, buffers: SceneBuffers) {
        for (_, view) in buffers.views {
            self.context.destroy_texel_view(view);
        }
        for (_, b) in buffers.buffers {
            self.context.destroy_buffer(b);
        }
    }

    /// Makes the descriptor set for the buffers of `parts` (the scene's and the run's, in
    /// one part or two), records with `record` between two timestamps, copies the run's
    /// result to the read-back buffer, submits and waits. Returns the device time where
    /// timestamps are supported.
    fn run(
        &self,
        parts: &[&SceneBuffers],
        ranges: DynamicRanges,
        record: impl FnOnce(&Renderer, vk::CommandBuffer, vk::DescriptorSet),
    ) -> Result<Option<f64>, Error> {
        let ctx = &self.context;
        let device = &ctx.device;
        let pipelines = self
            .pipelines
            .as_ref()
            .ok_or_else(|| Error::Gpu("no pipelines".into()))?;
        let texels = ctx.texel_buffers;
        let sizes: Vec<vk::DescriptorPoolSize> = [
            vk::DescriptorType::UNIFORM_BUFFER,
            texels.descriptor_type(),
            vk::DescriptorType::STORAGE_BUFFER,
            vk::DescriptorType::STORAGE_BUFFER_DYNAMIC,
        ]
        .into_iter()
        .map(|ty| vk::DescriptorPoolSize {
            ty,
            descriptor_count: (0..BINDING_COUNT)
                .filter(|&b| descriptor_type(b, texels) == ty)
                .count() as u32,
        })
        .collect();
        let pool_info = vk::DescriptorPoolCreateInfo::default()
            .max_sets(1)
            .pool_sizes(&sizes);
        // SAFETY: valid create info; the pool is destroyed below, after the work is done.
        let pool = unsafe { device.create_descriptor_pool(&pool_info, None) }
            .map_err(vk_error("creating the descriptor pool"))?;
        let query_pool = if ctx.timestamps {
            let info = vk::QueryPoolCreateInfo::default()
                .query_type(vk::QueryType::TIMESTAMP)
                .query_count(2);
            // SAFETY: as above.
            unsafe { device.create_query_pool(&info, None) }.ok()
        } else {
            None
        };
        let buffers = Bound(parts);
        let readback_from = buffers.readback_from();
        let result = (|| {
            let layouts = [pipelines.set_layout];
            let alloc_info = vk::DescriptorSetAllocateInfo::default()
                .descriptor_pool(pool)
                .set_layouts(&layouts);
            // SAFETY: the pool has room for exactly this set.
            let set = unsafe { device.allocate_descriptor_sets(&alloc_info) }
                .map_err(vk_error("allocating the descriptor set"))?[0];
            let infos: Vec<(u32, vk::DescriptorBufferInfo)> = (0..BINDING_COUNT)
                .map(|binding| {
                    let range = match binding {
                        BINDING_OUTPUT => ranges.output,
                        BINDING_RAYS => ranges.rays,
                        BINDING_RAY_HITS => ranges.hits,
                        _ => vk::WHOLE_SIZE,
                    };
                    let buffer = buffers.get(binding).buffer;
                    let range = if is_dynamic(binding) {
                        range.min(buffers.get(binding).size)
                    } else {
                        range
                    };
                    (
                        binding,
                        vk::DescriptorBufferInfo {
                            buffer,
                            offset: 0,
                            range,
                        },
                    )
                })
                .collect();
            let writes = infos
                .iter()
                .map(|(binding, info)| {
                    let write = vk::WriteDescriptorSet::default()
                        .dst_set(set)
                        .dst_binding(*binding)
                        .descriptor_type(descriptor_type(*binding, texels));
                    if texel_format(*binding).is_none() {
                        return Ok(write.buffer_info(std::slice::from_ref(info)));
                    }
                    // `try_upload` makes a view for every texel binding; a miss is a bug.
                    let view = buffers
                        .view(*binding)
                        .ok_or_else(|| Error::Gpu(format!("binding {binding} has no view")))?;
                    Ok(write.texel_buffer_view(std::slice::from_ref(view)))
                })
                .collect::<Result<Vec<vk::WriteDescriptorSet>, Error>>()?;
            // SAFETY: every buffer in `writes` is alive; the set is not in use.
            unsafe { device.update_descriptor_sets(&writes, &[]) };
            let copy_bytes = buffers.get(TAG_READBACK).size;
            ctx.submit_and_wait(|device, cb| {
                // SAFETY: recording state; the query pool is alive until the fence signals.
                unsafe {
                    if let Some(q) = query_pool {
                        device.cmd_reset_query_pool(cb, q, 0, 2);
                        device.cmd_write_timestamp(cb, vk::PipelineStageFlags::TOP_OF_PIPE, q, 0);
                    }
                }
                record(self, cb, set);
                barrier(
                    device,
                    cb,
                    (
                        vk::PipelineStageFlags::COMPUTE_SHADER,
                        vk::AccessFlags::SHADER_WRITE,
                    ),
                    (
                        vk::PipelineStageFlags::TRANSFER,
                        vk::AccessFlags::TRANSFER_READ,
                    ),
                );
                // SAFETY: as above; the copy lies within both buffers.
                unsafe {
                    if let Some(q) = query_pool {
                        device.cmd_write_timestamp(
                            cb,
                            vk::PipelineStageFlags::BOTTOM_OF_PIPE,
                            q,
                            1,
                        );
                    }
                    device.cmd_copy_buffer(
                        cb,
                        buffers.get(readback_from).buffer,
                        buffers.get(TAG_READBACK).buffer,
                        &[vk::BufferCopy {
                            src_offset: 0,
                            dst_offset: 0,
                            size: copy_bytes,
                        }],
                    );
                }
                barrier(
                    device,
                    cb,
                    (
                        vk::PipelineStageFlags::TRANSFER,
                        vk::AccessFlags::TRANSFER_WRITE,
                    ),
                    (vk::PipelineStageFlags::HOST, vk::AccessFlags::HOST_READ),
                );
            })?;
            let gpu_seconds = query_pool.and_then(|q| {
                let mut stamps = [0u64; 2];
                // SAFETY: both queries were written by the completed submission.
                unsafe {
                    device.get_query_pool_results(q, 0, &mut stamps, vk::QueryResultFlags::TYPE_64)
                }
                .ok()
                .map(|_| {
                    stamps[1].saturating_sub(stamps[0]) as f64
                        * ctx.info.timestamp_period_ns as f64
                        * 1e-9
                })
            });
            Ok(gpu_seconds)
        })();
        // SAFETY: the submission has completed (or never started); nothing uses the pools.
        unsafe {
            if let Some(q) = query_pool {
                device.destroy_query_pool(q, None);
            }
            device.destroy_descriptor_pool(pool, None);
        }
        result
    }

    fn bind(
        &self,
        cb: vk::CommandBuffer,
        set: vk::DescriptorSet,
        pipeline: vk::Pipeline,
        offsets: [u32; 3],
    ) {
        let Some(p) = self.pipelines.as_ref() else {
            return;
        };
        let device = &self.context.device;
        // SAFETY: recording state; `set` matches the pipeline layout, and the dynamic
        // offsets (output, rays, hits, in binding order) keep every range in its buffer.
        unsafe {
            device.cmd_bind_pipeline(cb, vk::PipelineBindPoint::COMPUTE, pipeline);
            device.cmd_bind_descriptor_sets(
                cb,
                vk::PipelineBindPoint::COMPUTE,
                p.layout,
                0,
                &[set],
                &offsets,
            );
        }
    }

    /// Pushes `tile` and dispatches `groups` workgroups, one deep: the kernels'
    /// `not_inlined` (shaders/common.glsl) counts on a depth of one.
    fn push_and_dispatch(&self, cb: vk::CommandBuffer, tile: &GpuTile, groups: [u32; 2]) {
        let Some(p) = self.pipelines.as_ref() else {
            return;
        };
        let device = &self.context.device;
        // SAFETY: recording state with a compute pipeline bound; the push range is the
        // layout's.
        unsafe {
            device.cmd_push_constants(
                cb,
                p.layout,
                vk::ShaderStageFlags::COMPUTE,
                0,
                bytemuck::bytes_of(tile),
            );
            device.cmd_dispatch(cb, groups[0], groups[1], 1);
        }
    }

    /// The Gouraud pass (`kernels.1`, where the output needs it) and the render kernel
    /// (`kernels.0`) for `aov`, tile by tile, band by band.
    fn record_render(
        &self,
        scene: &PreparedScene,
        bands: &OutputBands,
        kernels: (vk::Pipeline, Option<vk::Pipeline>),
        aov: u32,
        cb: vk::CommandBuffer,
        set: vk::DescriptorSet,
    ) {
        let (kernel, vertex) = kernels;
        let device = &self.context.device;
        if let Some(vertex) = vertex {
            self.bind(cb, set, vertex, [0; 3]);
            // One dispatch per slice of vertices that fits maxComputeWorkGroupCount; the
            // push constants' origin_x is the slice's first vertex.
            let slice = self.dispatch_groups() * VERTEX_WORKGROUP_SIZE;
            let vertex_count = scene.vertices.len() as u32;
            for first in (0..vertex_count).step_by(slice as usize) {
                let count = slice.min(vertex_count - first);
                let tile = GpuTile {
                    origin_x: first,
                    width: count,
                    height: 1,
                    ..GpuTile::default()
                };
                self.push_and_dispatch(cb, &tile, [count.div_ceil(VERTEX_WORKGROUP_SIZE), 1]);
            }
            barrier(
                device,
                cb,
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
        let crop = scene.crop;
        for band in 0..bands.count {
            let first_row = crop.y0 + band * bands.rows;
            let last_row = (first_row + bands.rows).min(crop.y1);
            let output_offset = (band as u64 * bands.band_bytes) as u32;
            self.bind(cb, set, kernel, [output_offset, 0, 0]);
            let size = if self.context.info.is_cpu() {
                CPU_TILE_SIZE
            } else {
                TILE_SIZE
            };
            for tile_y in (first_row..last_row).step_by(size as usize) {
                for tile_x in (crop.x0..crop.x1).step_by(size as usize) {
                    let (width, height) = (size.min(crop.x1 - tile_x), size.min(last_row - tile_y));
                    let groups = [
                        width.div_ceil(RENDER_WORKGROUP_WIDTH),
                        height.div_ceil(RENDER_WORKGROUP_HEIGHT),
                    ];
                    let tile = GpuTile {
                        origin_x: tile_x,
                        origin_y: tile_y,
                        width,
                        height,
                        output_first_pixel: first_row * scene.width(),
                        aov,
                        group_stride: self.group_stride(groups[1]),
                        _pad: 0,
                    };
                    self.push_and_dispatch(cb, &tile, groups);
                }
            }
        }
    }

    /// The order of a dispatch's `rows` of workgroups (`GpuTile::group_stride`): spread
    /// by [`group_stride`] on a device that runs on the processor, whose threads take a
    /// dispatch's workgroups in contiguous ranges; in order elsewhere, where the hardware
    /// hands out workgroups as others finish and neighbouring ones share caches.
    fn group_stride(&self, rows: u32) -> u32 {
        if self.context.info.is_cpu() {
            group_stride(rows)
        } else {
            1
        }
    }

    /// Workgroups a one-dimensional dispatch over a list covers at most: the device's
    /// `maxComputeWorkGroupCount[0]`, and no more than [`MAX_DISPATCH_GROUPS`].
    fn dispatch_groups(&self) -> u32 {
        self.context.info.max_compute_work_group_count[0].min(MAX_DISPATCH_GROUPS)
    }

    /// The trace kernel over `ray_count` rays, in chunks of `chunk` rays each bound at its
    /// own offset, in dispatches of at most [`Renderer::dispatch_groups`] workgroups,
    /// with `mode` (in `GpuTile::height`) and `scheme` (in `origin_y`). The layout kernel
    /// is recorded the same way, over a scene array's elements in one chunk, its binding
    /// as the mode.
    fn record_trace(
        &self,
        trace: vk::Pipeline,
        ray_count: usize,
        chunk: usize,
        (mode, scheme): (u32, TraceScheme),
        cb: vk::CommandBuffer,
        set: vk::DescriptorSet,
    ) {
        let per_group = TRACE_WORKGROUP_SIZE * scheme.rays_per_invocation();
        let per_dispatch = (self.dispatch_groups() * per_group) as usize;
        // Every chunk's bound range is `chunk` rays, and must lie within the buffers: the
        // last, where it would run past their end, is bound that much earlier, and its
        // dispatches skip the rays before it.
        let last_bound = padded_rays(ray_count, chunk).saturating_sub(chunk);
        for chunk_start in (0..ray_count).step_by(chunk) {
            let chunk_len = chunk.min(ray_count - chunk_start);
            let bound = chunk_start.min(last_bound);
            let skip = chunk_start - bound;
            let offsets = [
                0,
                (bound * size_of::<GpuRay>()) as u32,
                (bound * size_of::<GpuRayHit>()) as u32,
            ];
            self.bind(cb, set, trace, offsets);
            for first in (0..chunk_len).step_by(per_dispatch) {
                let count = per_dispatch.min(chunk_len - first) as u32;
                let groups = count.div_ceil(per_group);
                // Refilled invocations stride over a one-row dispatch; the others take
                // spread rows of up to TRACE_ROW_GROUPS workgroups.
                let dims = match scheme {
                    TraceScheme::Refilled => [groups, 1],
                    _ => {
                        let row = (groups / TRACE_MIN_ROWS).clamp(1, TRACE_ROW_GROUPS);
                        [row, groups.div_ceil(row)]
                    }
                };
                let tile = GpuTile {
                    origin_x: (skip + first) as u32,
                    origin_y: scheme.code(),
                    width: count,
                    height: mode,
                    group_stride: self.group_stride(dims[1]),
                    ..GpuTile::default()
                };
                self.push_and_dispatch(cb, &tile, dims);
            }
        }
    }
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
/// memory's prefetchers (spreading single workgroups made small scenes' renders and traces
/// up to 1.2 times slower).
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

/// A scene kept on the device for the trace kernel ([`Renderer::resident`]): each trace
/// uploads only its rays and reads back only its hits. Its buffers are freed when it is
/// dropped; the renderer stays borrowed until then, so that its pipelines stay the
/// scene's.
pub struct ResidentScene<'r, 's> {
    renderer: &'r mut Renderer,
    scene: &'s PreparedScene,
    /// `None` only once dropped.
    buffers: Option<SceneBuffers>,
}

impl ResidentScene<'_, '_> {
    /// [`Renderer::trace`] through the resident scene.
    pub fn trace(
        &mut self,
        rays: &[GpuRay],
        mode: u32,
    ) -> Result<(Vec<GpuRayHit>, TraceStats), Error> {
        let scheme = TraceScheme::pick(&self.renderer.context.info, rays);
        self.trace_in(rays, mode, scheme)
    }

    /// [`Renderer::trace_in`] through the resident scene; the wall time counts the rays'
    /// upload, the dispatches and the hits' read-back.
    pub fn trace_in(
        &mut self,
        rays: &[GpuRay],
        mode: u32,
        scheme: TraceScheme,
    ) -> Result<(Vec<GpuRayHit>, TraceStats), Error> {
        let start = Instant::now();
        let renderer = &mut *self.renderer;
        let limit = renderer.context.info.max_storage_buffer_range as u64;
        let chunk = (limit / size_of::<GpuRay>() as u64) / RAY_CHUNK_ALIGN * RAY_CHUNK_ALIGN;
        let chunk = chunk.max(RAY_CHUNK_ALIGN) as usize;
        let padded = padded_rays(rays.len(), chunk);
        let ray_bytes = (padded * (size_of::<GpuRay>() + size_of::<GpuRayHit>())) as u64;
        renderer.check_memory(self.scene, 16 + ray_bytes)?;
        let hit_bytes = (rays.len() * size_of::<GpuRayHit>()) as u64;
        let run = renderer.upload(
            None,
            Some(&RunBuffers {
                output_bytes: 16,
                rays: (rays, padded),
                hits_bytes: (padded * size_of::<GpuRayHit>()) as u64,
                readback_from: BINDING_RAY_HITS,
                readback_bytes: hit_bytes,
            }),
        )?;
        // Each chunk is bound at a dynamic offset with this many rays.
        let bound = chunk.min(rays.len().max(1));
        let ranges = DynamicRanges {
            output: 16,
            rays: (bound * size_of::<GpuRay>()) as u64,
            hits: (bound * size_of::<GpuRayHit>()) as u64,
        };
        let scene_buffers = self.buffers.as_ref().expect("alive until dropped");
        let result = renderer
            .pipelines()
            .and_then(|p| p.kernel(Kernel::Trace))
            .and_then(|trace| {
                renderer.run(&[scene_buffers, &run], ranges, |r, cb, set| {
                    r.record_trace(trace, rays.len(), chunk, (mode, scheme), cb, set)
                })
            });
        let hits = result.and_then(|gpu_seconds| {
            let mapped = run.get(TAG_READBACK).mapped()?;
            let hits: Vec<GpuRayHit> = bytemuck::cast_slice(&mapped[..hit_bytes as usize]).to_vec();
            Ok((hits, gpu_seconds))
        });
        renderer.destroy_scene_buffers(run);
        let (hits, gpu_seconds) = hits?;
        Ok((
            hits,
            TraceStats {
                wall_seconds: start.elapsed().as_secs_f64(),
                gpu_seconds,
                scheme,
            },
        ))
    }
}

impl Drop for ResidentScene<'_, '_> {
    fn drop(&mut self) {
        if let Some(buffers) = self.buffers.take() {
            self.renderer.destroy_scene_buffers(buffers);
        }
    }
}

/// The rays that the buffers of a trace of `count` rays in chunks of `chunk` hold: `count`
/// in one chunk, else `count` rounded up to [`RAY_CHUNK_ALIGN`], so that the last chunk
/// can be bound whole at an aligned offset before the end.
fn padded_rays(count: usize, chunk: usize) -> usize {
    if count <= chunk {
        count
    } else {
        count.next_multiple_of(RAY_CHUNK_ALIGN as usize)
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

fn barrier(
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

impl Context {
    /// Records one command buffer with `record`, submits it, and waits for it.
    pub(crate) fn submit_and_wait(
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
        let result = (|| {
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
        })();
        // SAFETY: the command buffer has completed; destroying the pool frees it.
        unsafe { device.destroy_command_pool(pool, None) };
        result
    }
}

impl Drop for Renderer {
    fn drop(&mut self) {
        if let Some(p) = self.pipelines.take() {
            // SAFETY: no work is pending (every run waits for its submission), but wait
            // for the device anyway before destroying what it may still reference.
            unsafe {
                let _ = self.context.device.device_wait_idle();
            }
            self.context.destroy_pipelines(p);
        }
    }
}

/// How the image is split into bands of rows, each bound at a dynamic offset so that no
/// binding exceeds `maxStorageBufferRange`. Tiles never straddle two bands.
struct OutputBands {
    rows: u32,
    count: u32,
    band_bytes: u64,
    buffer_bytes: u64,
}

impl OutputBands {
    fn new(scene: &PreparedScene, ctx: &Context) -> Result<OutputBands, Error> {
        let row_bytes = scene.width() as u64 * PIXEL_BYTES;
        let limit = ctx.info.max_storage_buffer_range as u64;
        let height = scene.crop.height();
        let rows = if row_bytes * height as u64 <= limit {
            height
        } else {
            // Whole multiples of BAND_ALIGN_ROWS keep every band's offset a multiple of
            // 256 bytes, the largest minStorageBufferOffsetAlignment Vulkan allows.
            let rows = (limit / row_bytes) as u32 / BAND_ALIGN_ROWS * BAND_ALIGN_ROWS;
            if rows == 0 {
                return Err(Error::Gpu(format!(
                    "image width {} is too large for {}: {BAND_ALIGN_ROWS} rows need {}, more than maxStorageBufferRange ({})",
                    scene.width(),
                    ctx.info.name,
                    human_bytes(row_bytes * BAND_ALIGN_ROWS as u64),
                    human_bytes(limit)
                )));
            }
            rows
        };
        let count = height.div_ceil(rows);
        let band_bytes = rows as u64 * row_bytes;
        Ok(OutputBands {
            rows,
            count,
            band_bytes,
            buffer_bytes: band_bytes * count as u64,
        })
    }
}

/// Bytes of the output rows of the scene's crop, whole frame width: what a render reads
/// back (the columns are cut out on the host).
fn crop_rows_bytes(scene: &PreparedScene) -> u64 {
    scene.width() as u64 * scene.crop.height() as u64 * PIXEL_BYTES
}

fn as_bytes<T: Pod>(items: &[T]) -> &[u8] {
    bytemuck::cast_slice(items)
}

/// The bytes of the scene's array at `binding` as they are uploaded (empty for a binding
/// that is none).
pub fn scene_array(scene: &PreparedScene, binding: u32) -> Vec<u8> {
    scene_arrays(scene)
        .into_iter()
        .find(|a| a.binding == binding)
        .map_or(Vec::new(), |a| {
            let mut out = vec![0; a.bytes.len()];
            a.bytes.write_to(&mut out);
            out
        })
}

/// Where the bytes of an upload come from.
#[derive(Clone, Copy)]
enum Bytes<'a> {
    /// In memory as they are uploaded.
    Slice(&'a [u8]),
    /// The triangles in the wide tree's leaf order: `triangles[slots[i]]`, gathered as
    /// they are written, so that the host never holds a second copy of them.
    Gathered(&'a [GpuTriangle], &'a [u32]),
    /// The slice, then zeros to this many bytes in all.
    Padded(&'a [u8], usize),
}

impl Bytes<'_> {
    fn len(&self) -> usize {
        match self {
            Bytes::Slice(bytes) => bytes.len(),
            Bytes::Gathered(_, slots) => slots.len() * size_of::<GpuTriangle>(),
            Bytes::Padded(bytes, len) => bytes.len().max(*len),
        }
    }

    fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Writes the bytes to `out`, which is exactly `len()` long.
    fn write_to(&self, out: &mut [u8]) {
        match self {
            Bytes::Slice(bytes) => out.copy_from_slice(bytes),
            Bytes::Gathered(triangles, slots) => {
                let chunks = out.chunks_exact_mut(size_of::<GpuTriangle>());
                for (chunk, &slot) in chunks.zip(slots.iter()) {
                    chunk.copy_from_slice(bytemuck::bytes_of(&triangles[slot as usize]));
                }
            }
            Bytes::Padded(bytes, _) => {
                let (head, tail) = out.split_at_mut(bytes.len());
                head.copy_from_slice(bytes);
                tail.fill(0);
            }
        }
    }
}

/// One of the scene's arrays: its binding, its bytes and the size of one element.
struct SceneArray<'a> {
    binding: u32,
    bytes: Bytes<'a>,
    element_bytes: usize,
}

impl SceneArray<'_> {
    fn new<T: Pod>(binding: u32, items: &[T]) -> SceneArray<'_> {
        SceneArray {
            binding,
            bytes: Bytes::Slice(as_bytes(items)),
            element_bytes: size_of::<T>(),
        }
    }
}

/// The scene's arrays.
fn scene_arrays(scene: &PreparedScene) -> Vec<SceneArray<'_>> {
    vec![
        SceneArray::new(BINDING_NODES, &scene.wide_nodes),
        SceneArray {
            binding: BINDING_TRIANGLES,
            bytes: Bytes::Gathered(&scene.triangles, &scene.wide_slots),
            element_bytes: size_of::<GpuTriangle>(),
        },
        SceneArray::new(BINDING_TRIANGLE_INDICES, &scene.triangle_indices),
        SceneArray::new(BINDING_VERTICES, &scene.vertices),
        SceneArray::new(BINDING_VERTEX_MATERIALS, &scene.vertex_materials),
        SceneArray::new(BINDING_MATERIALS, &scene.materials),
        SceneArray::new(BINDING_LIGHTS, &scene.lights),
        SceneArray::new(BINDING_SPHERES, &scene.spheres),
        SceneArray::new(BINDING_PLANES, &scene.planes),
        SceneArray::new(BINDING_TEXTURES, &scene.textures),
        SceneArray::new(BINDING_TEXELS, &scene.texels),
    ]
}

/// The scene's spheres and planes as [`GpuAnalytic`] holds them: a kind that fits in
/// full, as `Specialization::for_scene` counts it, and zeros for one that does not.
fn analytic_block(scene: &PreparedScene) -> GpuAnalytic {
    let mut block = GpuAnalytic::default();
    if uniform_count(scene.spheres.len(), ANALYTIC_SPHERES) != COUNT_FROM_FRAME {
        block.spheres[..scene.spheres.len()].copy_from_slice(&scene.spheres);
    }
    if uniform_count(scene.planes.len(), ANALYTIC_PLANES) != COUNT_FROM_FRAME {
        block.planes[..scene.planes.len()].copy_from_slice(&scene.planes);
    }
    block
}

fn vertex_colors_bytes(scene: &PreparedScene) -> u64 {
    if scene.has_gouraud() {
        scene.vertices.len() as u64 * 32
    } else {
        16
    }
}

fn binding_name(binding: u32) -> &'static str {
    match binding {
        BINDING_FRAME => "frame",
        BINDING_NODES => "BVH nodes",
        BINDING_TRIANGLES => "triangles",
        BINDING_TRIANGLE_INDICES => "triangle indices",
        BINDING_VERTICES => "vertices",
        BINDING_VERTEX_MATERIALS => "vertex materials",
        BINDING_MATERIALS => "materials",
        BINDING_LIGHTS => "lights",
        BINDING_SPHERES => "spheres",
        BINDING_PLANES => "planes",
        BINDING_VERTEX_COLORS => "vertex colours",
        BINDING_RAYS => "rays",
        BINDING_RAY_HITS => "ray hits",
        BINDING_TEXTURES => "textures",
        BINDING_TEXELS => "texels",
        BINDING_ANALYTIC => "spheres and planes (uniform)",
        _ => "output",
    }
}

/// `bytes` in B, KiB, MiB or GiB with one decimal.
pub fn human_bytes(bytes: u64) -> String {
    const UNITS: [&str; 4] = ["B", "KiB", "MiB", "GiB"];
    let mut value = bytes as f64;
    let mut unit = 0;
    while value >= 1024.0 && unit + 1 < UNITS.len() {
        value /= 1024.0;
        unit += 1;
    }
    if unit == 0 {
        format!("{bytes} B")
    } else {
        format!("{value:.1} {}", UNITS[unit])
    }
}

/// Uploads `uploads` (binding, bytes, usage) into device-local buffers through one staging
/// buffer, which [`Renderer::upload`] destroys afterwards.
fn upload_staged(
    ctx: &mut Context,
    uploads: &[(u32, Bytes<'_>, vk::BufferUsageFlags)],
    made: &mut SceneBuffers,
) -> Result<(), Error> {
    let total: u64 = uploads.iter().map(|(_, b, _)| b.len() as u64).sum();
    let staging = ctx.create_buffer(
        "staging",
        total,
        vk::BufferUsageFlags::TRANSFER_SRC,
        MemoryLocation::CpuToGpu,
    )?;
    made.buffers.push((TAG_STAGING, staging));
    let mut regions = Vec::new();
    let mut offset = 0u64;
    for &(binding, bytes, usage) in uploads {
        let buffer = ctx.create_buffer(
            binding_name(binding),
            bytes.len() as u64,
            usage,
            MemoryLocation::GpuOnly,
        )?;
        if !bytes.is_empty() {
            regions.push((
                buffer.buffer,
                vk::BufferCopy {
                    src_offset: offset,
                    dst_offset: 0,
                    size: bytes.len() as u64,
                },
            ));
        }
        made.buffers.push((binding, buffer));
        offset += bytes.len() as u64;
    }
    {
        let staging = made
            .buffers
            .iter_mut()
            .find(|(t, _)| *t == TAG_STAGING)
            .map(|(_, b)| b)
            .ok_or_else(|| Error::Gpu("staging buffer".into()))?;
        let mapped = staging.mapped_mut()?;
        let mut offset = 0usize;
        for &(_, bytes, _) in uploads {
            bytes.write_to(&mut mapped[offset..offset + bytes.len()]);
            offset += bytes.len();
        }
    }
    let staging_buffer = made.get(TAG_STAGING).buffer;
    ctx.submit_and_wait(|device, cb| {
        for (dst, region) in &regions {
            // SAFETY: both buffers are alive and the region lies within them.
            unsafe { device.cmd_copy_buffer(cb, staging_buffer, *dst, &[*region]) };
        }
        barrier(
            device,
            cb,
            (
                vk::PipelineStageFlags::TRANSFER,
                vk::AccessFlags::TRANSFER_WRITE,
            ),
            (
                vk::PipelineStageFlags::COMPUTE_SHADER,
                vk::AccessFlags::SHADER_READ | vk::AccessFlags::UNIFORM_READ,
            ),
        );
    })
}

/// The render kernel that writes `aov`.
fn render_kernel(aov: u32) -> Kernel {
    if aov == AOV_COLOR {
        Kernel::Render
    } else {
        Kernel::RenderAov
    }
}

/// Whether a render of `aov` runs the Gouraud pass over the vertices first.
fn needs_vertex_pass(scene: &PreparedScene, aov: u32) -> bool {
    scene.has_gouraud() && aov == AOV_COLOR
}
