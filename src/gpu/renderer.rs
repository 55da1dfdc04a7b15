//! The GPU backend's renderer: a scene uploaded, the kernels run over it, the results
//! read back with one copy. [`Renderer::render`] runs the Gouraud pass and the render
//! kernel tile by tile; [`Renderer::trace`] the trace kernel over a list of rays; a
//! [`ResidentScene`] keeps a scene on the device for batch after batch of traces.

use std::time::Instant;

use ash::vk;
use glam::Vec3;

use super::bindings::DynamicRanges;
use super::buffers::{BoundBuffers, BufferSet};
use super::commands::{RAY_CHUNK_ALIGN, Recorder, padded_rays};
use super::context::{Context, ContextOptions};
use super::limits::{self, OutputBands, crop_rows_bytes};
use super::pipeline::{self, Pipelines, Shader};
use super::sync::barrier;
use super::upload::RunUpload;
use crate::RenderStats;
use crate::abi::{Aov, Binding, GpuRay, GpuRayHit, Query, TraceScheme};
use crate::error::Error;
use crate::image_io::Image;
use crate::prepare::PreparedScene;

/// Device and wall time of one trace.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TraceStats {
    /// Upload, dispatch and read-back.
    pub wall_seconds: f64,
    /// From timestamp queries around the dispatches, where the queue supports them.
    pub gpu_seconds: Option<f64>,
    /// How the trace kernel handed the rays to its invocations ([`TraceScheme::pick`]);
    /// `None` for the CPU backend.
    pub scheme: Option<TraceScheme>,
}

/// The GPU backend: a Vulkan context and the pipelines for the last scene's
/// specialization.
pub struct Renderer {
    pipelines: Option<Pipelines>,
    context: Context,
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
        self.render_aov(scene, Aov::Color)
    }

    /// Renders the image ([`Aov::Color`]) or one of the outputs beside it.
    pub fn render_aov(
        &mut self,
        scene: &PreparedScene,
        aov: Aov,
    ) -> Result<(Image, RenderStats), Error> {
        let mut images = self.render_aovs(scene, &[aov])?;
        Ok(images.remove(0))
    }

    /// Renders several outputs of `scene` in order, uploading the scene once. The first
    /// output's wall time includes the upload.
    pub fn render_aovs(
        &mut self,
        scene: &PreparedScene,
        aovs: &[Aov],
    ) -> Result<Vec<(Image, RenderStats)>, Error> {
        let start = Instant::now();
        self.context.check_ranges(scene)?;
        let bands = OutputBands::new(scene, &self.context)?;
        self.context.check_memory(scene, bands.buffer_bytes)?;
        let shaders: Vec<Shader> = aovs
            .iter()
            .flat_map(|&aov| {
                let vertex = needs_vertex_pass(scene, aov).then_some(Shader::VERTEX);
                std::iter::once(Shader::render(aov != Aov::Color)).chain(vertex)
            })
            .collect();
        self.ensure_pipelines(scene, &shaders)?;
        // The crop's rows are rendered and read back whole; the columns are cut out here.
        let run = RunUpload::image(bands.buffer_bytes, crop_rows_bytes(scene));
        let buffers = self.context.upload(Some(scene), Some(&run))?;
        let mut since = start;
        let images = aovs
            .iter()
            .map(|&aov| {
                let image = self.render_uploaded(scene, &bands, &buffers, aov, since);
                since = Instant::now();
                image
            })
            .collect();
        self.context.destroy_buffer_set(buffers);
        images
    }

    /// One output of a scene already uploaded in `buffers`; the wall time counts from
    /// `start`.
    fn render_uploaded(
        &self,
        scene: &PreparedScene,
        bands: &OutputBands,
        buffers: &BufferSet,
        aov: Aov,
        start: Instant,
    ) -> Result<(Image, RenderStats), Error> {
        let crop = scene.crop;
        let ranges = DynamicRanges {
            output: bands.band_bytes,
            ..DynamicRanges::UNUSED
        };
        let pipelines = self.pipelines()?;
        let kernel = pipelines.get(Shader::render(aov != Aov::Color))?;
        let vertex = needs_vertex_pass(scene, aov)
            .then(|| pipelines.get(Shader::VERTEX))
            .transpose()?;
        let gpu_seconds = self.run(&BoundBuffers(&[buffers]), ranges, |r| {
            if let Some(vertex) = vertex {
                r.vertex_pass(scene, vertex);
            }
            r.render(scene, bands, kernel, aov);
        })?;
        let mapped = buffers.readback_bytes()?;
        let floats: &[[f32; 4]] = bytemuck::cast_slice(&mapped[..crop_rows_bytes(scene) as usize]);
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

    /// Traces `rays` through `scene` with the trace kernel for `query`: one hit per ray,
    /// in order, in the scheme [`TraceScheme::pick`] picks for the device and the rays.
    pub fn trace(
        &mut self,
        scene: &PreparedScene,
        rays: &[GpuRay],
        query: Query,
    ) -> Result<(Vec<GpuRayHit>, TraceStats), Error> {
        let scheme = TraceScheme::pick(&self.context.info, rays);
        self.trace_in(scene, rays, query, scheme)
    }

    /// [`Renderer::trace`] in the given scheme, whatever the device and the rays: every
    /// scheme finds the same hits on every device, only at another speed.
    pub fn trace_in(
        &mut self,
        scene: &PreparedScene,
        rays: &[GpuRay],
        query: Query,
        scheme: TraceScheme,
    ) -> Result<(Vec<GpuRayHit>, TraceStats), Error> {
        let start = Instant::now();
        let (hits, stats) = self.resident(scene)?.trace_in(rays, query, scheme)?;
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
        self.context.check_ranges(scene)?;
        self.context.check_memory(scene, 16)?;
        self.ensure_pipelines(scene, &[Shader::TRACE])?;
        let buffers = self.context.upload(Some(scene), None)?;
        Ok(ResidentScene {
            renderer: self,
            scene,
            buffers: Some(buffers),
        })
    }

    /// The scene's array at `binding` (one read through a texel buffer) as the kernels
    /// read it: each element copied through the function the kernels read it by, by the
    /// layout kernel, and read back. For the tests, which compare it with the array's
    /// bytes; renders never run the layout kernel.
    #[cfg(test)]
    pub(crate) fn copy_through_loaders(
        &mut self,
        scene: &PreparedScene,
        binding: Binding,
    ) -> Result<Vec<u8>, Error> {
        let Some(array) = super::upload::scene_arrays(scene)
            .into_iter()
            .find(|a| a.binding == binding)
        else {
            return Err(Error::Gpu(format!(
                "{binding:?} is no array read through a texel buffer"
            )));
        };
        let count = array.bytes.len() / array.element_bytes;
        let copy_bytes = (count * array.element_bytes) as u64;
        self.context.check_ranges(scene)?;
        self.context.check_memory(scene, copy_bytes)?;
        let limit = self.context.info.max_storage_buffer_range as u64;
        if copy_bytes > limit {
            return Err(Error::TooLargeForDevice(format!(
                "the {} copy needs {}, more than maxStorageBufferRange ({})",
                binding.abi().name,
                crate::units::human_bytes(copy_bytes),
                crate::units::human_bytes(limit)
            )));
        }
        self.ensure_pipelines(scene, &[Shader::LAYOUT])?;
        let run = RunUpload {
            output_bytes: 16,
            rays: (&[], 0),
            hits_bytes: copy_bytes,
            readback_from: Binding::RayHits,
            readback_bytes: copy_bytes,
        };
        let buffers = self.context.upload(Some(scene), Some(&run))?;
        let ranges = DynamicRanges {
            hits: copy_bytes.max(16),
            ..DynamicRanges::UNUSED
        };
        let copied = self
            .pipelines()
            .and_then(|p| p.get(Shader::LAYOUT))
            .and_then(|kernel| {
                self.run(&BoundBuffers(&[&buffers]), ranges, |r| {
                    r.copy_array(kernel, count, binding)
                })
            })
            .and_then(|_| Ok(buffers.readback_bytes()?[..copy_bytes as usize].to_vec()));
        self.context.destroy_buffer_set(buffers);
        copied
    }

    /// Bytes of device memory a render of the scene allocates: the scene's buffers and
    /// the output rows of its crop (a tile needs only its own rows). An image too large
    /// for one storage buffer is bound in bands of rows, and its output is rounded up to
    /// whole bands on top of this.
    pub fn device_bytes(scene: &PreparedScene) -> u64 {
        limits::scene_device_bytes(scene) + crop_rows_bytes(scene)
    }

    /// Bytes of the scene's arrays on the device (BVH, triangles, vertices, materials,
    /// lights, textures...), without the frame buffers.
    pub fn scene_buffer_bytes(scene: &PreparedScene) -> u64 {
        limits::scene_buffer_bytes(scene)
    }

    fn pipelines(&self) -> Result<&Pipelines, Error> {
        self.pipelines
            .as_ref()
            .ok_or_else(|| Error::Gpu("no pipelines".into()))
    }

    /// Layouts for the scene's specialization, and the pipelines of `shaders`.
    fn ensure_pipelines(&mut self, scene: &PreparedScene, shaders: &[Shader]) -> Result<(), Error> {
        let specialization = pipeline::specialization(scene);
        if self.pipelines.as_ref().map(|p| p.specialization) != Some(specialization) {
            if let Some(old) = self.pipelines.take() {
                self.context.destroy_pipelines(old);
            }
            self.pipelines = Some(self.context.create_pipelines(specialization)?);
        }
        if let Some(pipelines) = self.pipelines.as_mut() {
            for &shader in shaders {
                self.context.create_shader(pipelines, shader)?;
            }
        }
        Ok(())
    }

    /// Makes the descriptor set for `buffers` (the scene's and the run's, in one set or
    /// two), records with `record` between two timestamps, copies the run's result to the
    /// read-back buffer, submits and waits. Returns the device time where timestamps are
    /// supported.
    fn run(
        &self,
        buffers: &BoundBuffers,
        ranges: DynamicRanges,
        record: impl FnOnce(&Recorder),
    ) -> Result<Option<f64>, Error> {
        let ctx = &self.context;
        let pipelines = self.pipelines()?;
        let (readback, readback_from) = buffers.readback()?;
        let source = buffers.buffer(readback_from)?.buffer;
        let (pool, set) = ctx.create_set(pipelines.set_layout, buffers, ranges)?;
        let timestamps = ctx.create_timestamps();
        let submitted = ctx.submit_and_wait(|device, cb| {
            timestamps.start(device, cb);
            record(&Recorder {
                ctx,
                layout: pipelines.layout,
                cb,
                set,
            });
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
            timestamps.stop(device, cb);
            // SAFETY: recording state; the copy lies within both buffers (the read-back
            // buffer was made for exactly this many bytes of its source).
            unsafe {
                device.cmd_copy_buffer(
                    cb,
                    source,
                    readback.buffer,
                    &[vk::BufferCopy {
                        src_offset: 0,
                        dst_offset: 0,
                        size: readback.size,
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
        });
        let gpu_seconds = submitted.map(|()| ctx.elapsed(&timestamps));
        ctx.destroy_timestamps(timestamps);
        ctx.destroy_pool(pool);
        gpu_seconds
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

/// A scene kept on the device for the trace kernel ([`Renderer::resident`]): each trace
/// uploads only its rays and reads back only its hits. Its buffers are freed when it is
/// dropped; the renderer stays borrowed until then, so that its pipelines stay the
/// scene's.
pub struct ResidentScene<'r, 's> {
    renderer: &'r mut Renderer,
    scene: &'s PreparedScene,
    /// `None` only once dropped.
    buffers: Option<BufferSet>,
}

impl ResidentScene<'_, '_> {
    /// [`Renderer::trace`] through the resident scene.
    pub fn trace(
        &mut self,
        rays: &[GpuRay],
        query: Query,
    ) -> Result<(Vec<GpuRayHit>, TraceStats), Error> {
        let scheme = TraceScheme::pick(&self.renderer.context.info, rays);
        self.trace_in(rays, query, scheme)
    }

    /// [`Renderer::trace_in`] through the resident scene; the wall time counts the rays'
    /// upload, the dispatches and the hits' read-back.
    pub fn trace_in(
        &mut self,
        rays: &[GpuRay],
        query: Query,
        scheme: TraceScheme,
    ) -> Result<(Vec<GpuRayHit>, TraceStats), Error> {
        let start = Instant::now();
        let renderer = &mut *self.renderer;
        let limit = renderer.context.info.max_storage_buffer_range as u64;
        let chunk = (limit / size_of::<GpuRay>() as u64) / RAY_CHUNK_ALIGN * RAY_CHUNK_ALIGN;
        let chunk = chunk.max(RAY_CHUNK_ALIGN) as usize;
        let padded = padded_rays(rays.len(), chunk);
        let ray_bytes = (padded * (size_of::<GpuRay>() + size_of::<GpuRayHit>())) as u64;
        renderer.context.check_memory(self.scene, 16 + ray_bytes)?;
        let hit_bytes = (rays.len() * size_of::<GpuRayHit>()) as u64;
        let upload = RunUpload {
            output_bytes: 16,
            rays: (rays, padded),
            hits_bytes: (padded * size_of::<GpuRayHit>()) as u64,
            readback_from: Binding::RayHits,
            readback_bytes: hit_bytes,
        };
        let run = renderer.context.upload(None, Some(&upload))?;
        // Each chunk is bound at a dynamic offset with this many rays.
        let bound = chunk.min(rays.len().max(1));
        let ranges = DynamicRanges {
            output: 16,
            rays: (bound * size_of::<GpuRay>()) as u64,
            hits: (bound * size_of::<GpuRayHit>()) as u64,
        };
        let result = match self.buffers.as_ref() {
            Some(scene_buffers) => renderer
                .pipelines()
                .and_then(|p| p.get(Shader::TRACE))
                .and_then(|kernel| {
                    renderer.run(&BoundBuffers(&[scene_buffers, &run]), ranges, |r| {
                        r.trace(kernel, (rays.len(), chunk), query, scheme)
                    })
                }),
            None => Err(Error::Gpu("the resident scene was dropped".into())),
        };
        let hits = result.and_then(|gpu_seconds| {
            let mapped = run.readback_bytes()?;
            let hits: Vec<GpuRayHit> = bytemuck::cast_slice(&mapped[..hit_bytes as usize]).to_vec();
            Ok((hits, gpu_seconds))
        });
        renderer.context.destroy_buffer_set(run);
        let (hits, gpu_seconds) = hits?;
        Ok((
            hits,
            TraceStats {
                wall_seconds: start.elapsed().as_secs_f64(),
                gpu_seconds,
                scheme: Some(scheme),
            },
        ))
    }
}

impl Drop for ResidentScene<'_, '_> {
    fn drop(&mut self) {
        if let Some(buffers) = self.buffers.take() {
            self.renderer.context.destroy_buffer_set(buffers);
        }
    }
}

/// Whether a render of `aov` runs the Gouraud pass over the vertices first.
fn needs_vertex_pass(scene: &PreparedScene, aov: Aov) -> bool {
    scene.has_gouraud() && aov == Aov::Color
}
