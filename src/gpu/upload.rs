//! The scene's arrays and a run's buffers on the device: written in place where the
//! device works in the host's memory, else through one staging buffer.

use ash::vk;
use bytemuck::Pod;
use gpu_allocator::MemoryLocation;

use super::buffers::{Buffer, BufferSet};
use super::context::Context;
use super::sync::barrier;
use crate::abi::{
    ANALYTIC_PLANES, ANALYTIC_SPHERES, Binding, COUNT_FROM_FRAME, GpuAnalytic, GpuRay, GpuTriangle,
};
use crate::error::Error;
use crate::prepare::PreparedScene;

/// Where the bytes of an upload come from.
#[derive(Clone, Copy)]
pub(super) enum Bytes<'a> {
    /// In memory as they are uploaded.
    Slice(&'a [u8]),
    /// The triangles in the wide tree's leaf order: `triangles[slots[i]]`, gathered as
    /// they are written, so that the host never holds a second copy of them.
    Gathered(&'a [GpuTriangle], &'a [u32]),
    /// The slice, then zeros to this many bytes in all.
    Padded(&'a [u8], usize),
    /// Every texture's texels, one after another, copied from the scene's own.
    Texels(&'a [std::sync::Arc<[u32]>]),
}

impl Bytes<'_> {
    pub fn len(&self) -> usize {
        match self {
            Bytes::Slice(bytes) => bytes.len(),
            Bytes::Gathered(_, slots) => slots.len() * size_of::<GpuTriangle>(),
            Bytes::Padded(bytes, len) => bytes.len().max(*len),
            Bytes::Texels(textures) => textures.iter().map(|t| t.len() * 4).sum(),
        }
    }

    fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Writes the bytes to `out`, which is exactly `len()` long.
    pub fn write_to(&self, out: &mut [u8]) {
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
            Bytes::Texels(textures) => {
                let mut rest = out;
                for texels in textures.iter() {
                    let (head, tail) = rest.split_at_mut(texels.len() * 4);
                    head.copy_from_slice(bytemuck::cast_slice(texels));
                    rest = tail;
                }
            }
        }
    }

    /// The bytes as one vector.
    #[cfg(test)]
    pub fn to_vec(self) -> Vec<u8> {
        let mut out = vec![0; self.len()];
        self.write_to(&mut out);
        out
    }
}

/// One of the scene's arrays read through a texel buffer: its binding, its bytes and
/// the size of one element.
pub(super) struct SceneArray<'a> {
    pub binding: Binding,
    pub bytes: Bytes<'a>,
    /// Bytes of one element (the layout test copies them one by one).
    #[cfg_attr(not(test), allow(dead_code))]
    pub element_bytes: usize,
}

impl SceneArray<'_> {
    fn new<T: Pod>(binding: Binding, items: &[T]) -> SceneArray<'_> {
        SceneArray {
            binding,
            bytes: Bytes::Slice(bytemuck::cast_slice(items)),
            element_bytes: size_of::<T>(),
        }
    }
}

/// The scene's arrays, one for each texel binding.
pub(super) fn scene_arrays(scene: &PreparedScene) -> [SceneArray<'_>; 14] {
    [
        SceneArray::new(Binding::Nodes, &scene.wide_nodes),
        SceneArray {
            binding: Binding::Triangles,
            bytes: Bytes::Gathered(&scene.triangles, &scene.wide_slots),
            element_bytes: size_of::<GpuTriangle>(),
        },
        SceneArray::new(Binding::TriangleIndices, &scene.triangle_indices),
        SceneArray::new(Binding::Vertices, &scene.vertices),
        SceneArray::new(Binding::VertexMaterials, &scene.vertex_materials),
        SceneArray::new(Binding::Materials, &scene.materials),
        SceneArray::new(Binding::Lights, &scene.lights),
        SceneArray::new(Binding::Spheres, &scene.spheres),
        SceneArray::new(Binding::Planes, &scene.planes),
        SceneArray::new(Binding::Textures, &scene.textures),
        SceneArray {
            binding: Binding::Texels,
            bytes: Bytes::Texels(&scene.texels),
            element_bytes: size_of::<u32>(),
        },
        SceneArray::new(Binding::MaterialMaps, &scene.material_maps),
        SceneArray::new(Binding::TextureSlots, &scene.texture_slots),
        SceneArray::new(Binding::VertexAttributes, &scene.vertex_attributes),
    ]
}

/// Whether the analytic block holds a kind of which the scene has `count` and the block
/// `capacity`: the count as `GpuSpecialization::sphere_count` gives it where it fits,
/// else [`COUNT_FROM_FRAME`].
pub(super) fn analytic_count(count: usize, capacity: usize) -> u32 {
    if count <= capacity {
        count as u32
    } else {
        COUNT_FROM_FRAME
    }
}

/// The scene's spheres and planes as [`GpuAnalytic`] holds them: a kind that fits in
/// full, and zeros for one that does not.
fn analytic_block(scene: &PreparedScene) -> GpuAnalytic {
    let mut block = GpuAnalytic::default();
    if analytic_count(scene.spheres.len(), ANALYTIC_SPHERES) != COUNT_FROM_FRAME {
        block.spheres[..scene.spheres.len()].copy_from_slice(&scene.spheres);
    }
    if analytic_count(scene.planes.len(), ANALYTIC_PLANES) != COUNT_FROM_FRAME {
        block.planes[..scene.planes.len()].copy_from_slice(&scene.planes);
    }
    block
}

/// Bytes of the Gouraud pass's vertex colours (front and back `vec4` a vertex).
pub(super) fn vertex_colors_bytes(scene: &PreparedScene) -> u64 {
    if scene.has_gouraud() {
        scene.vertices.len() as u64 * 32
    } else {
        16
    }
}

/// What one run uploads and reads back beside the scene.
pub(super) struct RunUpload<'a> {
    /// Bytes of the output image buffer (16 when unused).
    pub output_bytes: u64,
    /// Rays for the trace kernel (empty for renders), and how many rays their buffer
    /// holds, zeros after them.
    pub rays: (&'a [GpuRay], usize),
    /// Bytes of the ray-hit buffer, where the layout kernel writes too (16 when unused).
    pub hits_bytes: u64,
    /// Which buffer the read-back copies, and how many bytes.
    pub readback_from: Binding,
    pub readback_bytes: u64,
}

impl RunUpload<'_> {
    /// A run that reads back `bytes` of the output image.
    pub fn image(output_bytes: u64, bytes: u64) -> RunUpload<'static> {
        RunUpload {
            output_bytes,
            rays: (&[], 0),
            hits_bytes: 16,
            readback_from: Binding::Output,
            readback_bytes: bytes,
        }
    }
}

/// A buffer to make: its binding, its bytes (or none, for the device alone to write) and
/// size, its usage and memory.
struct Planned<'a> {
    binding: Binding,
    bytes: Option<Bytes<'a>>,
    size: u64,
    usage: vk::BufferUsageFlags,
}

impl Context {
    /// Uploads the scene's arrays, the run's buffers, or both (a one-shot render or trace)
    /// into one set of buffers.
    pub(super) fn upload(
        &mut self,
        scene: Option<&PreparedScene>,
        run: Option<&RunUpload>,
    ) -> Result<BufferSet, Error> {
        let mut made = BufferSet::default();
        match self.try_upload(scene, run, &mut made) {
            Ok(()) => Ok(made),
            Err(e) => {
                self.destroy_buffer_set(made);
                Err(e)
            }
        }
    }

    fn try_upload(
        &mut self,
        scene: Option<&PreparedScene>,
        run: Option<&RunUpload>,
        made: &mut BufferSet,
    ) -> Result<(), Error> {
        let transfer = vk::BufferUsageFlags::TRANSFER_DST;
        let texel_usage = self.texel_buffers.buffer_usage();
        let storage_usage = vk::BufferUsageFlags::STORAGE_BUFFER | transfer;
        let uniform_usage = vk::BufferUsageFlags::UNIFORM_BUFFER | transfer;
        let read_back_usage =
            vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::TRANSFER_SRC;
        let analytic = scene.map(analytic_block);
        let mut planned: Vec<Planned> = Vec::new();
        fn upload(binding: Binding, bytes: Bytes<'_>, usage: vk::BufferUsageFlags) -> Planned<'_> {
            Planned {
                binding,
                size: bytes.len() as u64,
                bytes: Some(bytes),
                usage,
            }
        }
        if let (Some(scene), Some(analytic)) = (scene, &analytic) {
            for array in scene_arrays(scene) {
                planned.push(upload(array.binding, array.bytes, texel_usage));
            }
            planned.push(upload(
                Binding::Analytic,
                Bytes::Slice(bytemuck::bytes_of(analytic)),
                uniform_usage,
            ));
            planned.push(upload(
                Binding::Frame,
                Bytes::Slice(bytemuck::bytes_of(&scene.frame)),
                uniform_usage,
            ));
            planned.push(Planned {
                binding: Binding::VertexColors,
                bytes: None,
                size: vertex_colors_bytes(scene),
                usage: vk::BufferUsageFlags::STORAGE_BUFFER,
            });
        }
        if let Some(run) = run {
            let (rays, padded) = run.rays;
            planned.push(upload(
                Binding::Rays,
                Bytes::Padded(bytemuck::cast_slice(rays), padded * size_of::<GpuRay>()),
                storage_usage,
            ));
            for (binding, size) in [
                (Binding::Output, run.output_bytes),
                (Binding::RayHits, run.hits_bytes),
            ] {
                planned.push(Planned {
                    binding,
                    bytes: None,
                    size,
                    usage: read_back_usage,
                });
            }
        }
        if self.uploads_in_place() {
            self.upload_in_place(&planned, made)?;
        } else {
            self.upload_staged(&planned, made)?;
        }
        if let Some(run) = run {
            let readback = self.create_buffer(
                "read-back",
                run.readback_bytes,
                vk::BufferUsageFlags::TRANSFER_DST,
                MemoryLocation::GpuToCpu,
            )?;
            made.set_readback(readback, run.readback_from);
        }
        for (binding, buffer, view) in made.texel_buffers_without_views() {
            if let Some(format) = binding.texel_format() {
                *view = Some(self.create_texel_view(buffer, super::texels::vk_format(format))?);
            }
        }
        Ok(())
    }

    /// Each buffer in memory the host and the device share, written in place; the
    /// submission of the first dispatch makes host writes to this (coherent) memory
    /// visible to the device.
    fn upload_in_place(&mut self, planned: &[Planned], made: &mut BufferSet) -> Result<(), Error> {
        for p in planned {
            let location = match p.bytes {
                Some(_) => MemoryLocation::CpuToGpu,
                None => MemoryLocation::GpuOnly,
            };
            let buffer = self.create_buffer(p.binding.abi().name, p.size, p.usage, location)?;
            // Kept before it is written, so that a failure below still frees it.
            made.insert(p.binding, buffer);
            if let (Some(bytes), Some(buffer)) = (p.bytes, made.get_mut(p.binding)) {
                bytes.write_to(&mut buffer.mapped_mut()?[..bytes.len()]);
            }
        }
        Ok(())
    }

    /// Each buffer in device-local memory, the uploaded ones filled by copies from one
    /// staging buffer, destroyed once the copies are done.
    fn upload_staged(&mut self, planned: &[Planned], made: &mut BufferSet) -> Result<(), Error> {
        let total: u64 = planned
            .iter()
            .filter_map(|p| p.bytes.map(|b| b.len() as u64))
            .sum();
        let mut staging = self.create_buffer(
            "staging",
            total,
            vk::BufferUsageFlags::TRANSFER_SRC,
            MemoryLocation::CpuToGpu,
        )?;
        let result = self.fill_from_staging(planned, made, &mut staging);
        self.destroy_buffer(staging);
        result
    }

    fn fill_from_staging(
        &mut self,
        planned: &[Planned],
        made: &mut BufferSet,
        staging: &mut Buffer,
    ) -> Result<(), Error> {
        let mut regions = Vec::new();
        let mut offset = 0u64;
        {
            let mapped = staging.mapped_mut()?;
            for p in planned.iter().filter(|p| p.bytes.is_some()) {
                if let Some(bytes) = p.bytes.filter(|b| !b.is_empty()) {
                    let start = offset as usize;
                    bytes.write_to(&mut mapped[start..start + bytes.len()]);
                    regions.push((p.binding, offset, bytes.len() as u64));
                }
                offset += p.bytes.map_or(0, |b| b.len() as u64);
            }
        }
        for p in planned {
            let buffer = self.create_buffer(
                p.binding.abi().name,
                p.size,
                p.usage,
                MemoryLocation::GpuOnly,
            )?;
            made.insert(p.binding, buffer);
        }
        let mut copies = Vec::with_capacity(regions.len());
        for (binding, src_offset, size) in regions {
            let dst = made
                .get_mut(binding)
                .map(|b| b.buffer)
                .ok_or_else(|| Error::Gpu(format!("no buffer was made for {binding:?}")))?;
            copies.push((
                dst,
                vk::BufferCopy {
                    src_offset,
                    dst_offset: 0,
                    size,
                },
            ));
        }
        let source = staging.buffer;
        self.submit_and_wait(|device, cb| {
            for (dst, region) in &copies {
                // SAFETY: both buffers are alive and the region lies within them.
                unsafe { device.cmd_copy_buffer(cb, source, *dst, &[*region]) };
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
}
