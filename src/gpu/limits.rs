//! The device's limits as a run meets them: a scene's arrays against the texel-buffer and
//! storage-buffer ranges, its buffers against the device's memory, an image too large for
//! one binding split into bands of rows, and the longest dispatch over a list.

use super::context::Context;
use super::upload::{scene_arrays, vertex_colors_bytes};
use crate::abi::{Binding, GpuAnalytic, GpuFrame};
use crate::error::Error;
use crate::prepare::PreparedScene;
use crate::units::human_bytes;

/// Bytes of one output pixel (linear RGBA, f32).
pub(super) const PIXEL_BYTES: u64 = 16;

/// Output bands are a multiple of this many rows: 16 rows of 16-byte pixels are a multiple
/// of 256 bytes whatever the width, the largest minStorageBufferOffsetAlignment allowed.
const BAND_ALIGN_ROWS: u32 = 16;

/// Workgroups a one-dimensional dispatch covers at most: Vulkan's guaranteed minimum of
/// `maxComputeWorkGroupCount[0]`.
const MAX_DISPATCH_GROUPS: u32 = 65535;

/// How the image is split into bands of rows, each bound at a dynamic offset so that no
/// binding exceeds `maxStorageBufferRange`. Tiles never straddle two bands.
pub(super) struct OutputBands {
    pub rows: u32,
    pub count: u32,
    pub band_bytes: u64,
    pub buffer_bytes: u64,
}

impl OutputBands {
    pub fn new(scene: &PreparedScene, ctx: &Context) -> Result<OutputBands, Error> {
        let row_bytes = scene.width() as u64 * PIXEL_BYTES;
        let limit = ctx.info.max_storage_buffer_range as u64;
        let height = scene.crop.height();
        let rows = if row_bytes * height as u64 <= limit {
            height
        } else {
            // Whole multiples of BAND_ALIGN_ROWS keep every band's offset aligned.
            let rows = (limit / row_bytes) as u32 / BAND_ALIGN_ROWS * BAND_ALIGN_ROWS;
            if rows == 0 {
                return Err(Error::TooLargeForDevice(format!(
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
pub(super) fn crop_rows_bytes(scene: &PreparedScene) -> u64 {
    scene.width() as u64 * scene.crop.height() as u64 * PIXEL_BYTES
}

/// Bytes of the scene's arrays on the device (BVH, triangles, vertices, materials,
/// lights, textures...), without the frame buffers.
pub(crate) fn scene_buffer_bytes(scene: &PreparedScene) -> u64 {
    scene_arrays(scene)
        .iter()
        .map(|a| a.bytes.len().max(16) as u64)
        .sum()
}

/// Bytes of device memory every run on the scene allocates besides its output: the
/// scene's arrays, the frame, the analytic block and the Gouraud pass's vertex colours.
pub(super) fn scene_device_bytes(scene: &PreparedScene) -> u64 {
    scene_buffer_bytes(scene)
        + size_of::<GpuFrame>() as u64
        + size_of::<GpuAnalytic>() as u64
        + vertex_colors_bytes(scene)
}

impl Context {
    /// Refuses a scene with an array over `maxTexelBufferElements` (the arrays read
    /// through texel buffers) or `maxStorageBufferRange` (the others), naming it.
    pub(super) fn check_ranges(&self, scene: &PreparedScene) -> Result<(), Error> {
        let info = &self.info;
        if scene.wide_nodes.is_empty() && !scene.triangles.is_empty() {
            return Err(Error::Gpu(
                "the scene was prepared for the CPU only (RenderOptions::cpu_only), without the GPU's tree".into(),
            ));
        }
        let too_large = |message: String| {
            Err(Error::TooLargeForDevice(format!(
                "the scene is too large for {}: {message}",
                info.name
            )))
        };
        for array in scene_arrays(scene) {
            let Some(format) = array.binding.texel_format() else {
                continue;
            };
            let bytes = array.bytes.len() as u64;
            let texels = bytes.div_ceil(format.bytes());
            let limit = info.max_texel_buffer_elements as u64;
            if texels > limit {
                return too_large(format!(
                    "its {} buffer needs {texels} texels ({}), the device allows {limit} per texel buffer (maxTexelBufferElements)",
                    array.binding.abi().name,
                    human_bytes(bytes)
                ));
            }
        }
        let bytes = vertex_colors_bytes(scene);
        let limit = info.max_storage_buffer_range as u64;
        if bytes > limit {
            return too_large(format!(
                "its {} buffer needs {}, the device allows {} per storage buffer (maxStorageBufferRange)",
                Binding::VertexColors.abi().name,
                human_bytes(bytes),
                human_bytes(limit)
            ));
        }
        Ok(())
    }

    /// Refuses, before anything is allocated, a run whose buffers would not fit the
    /// device's memory: the scene's, and `run_bytes` more for the run's own (output, rays,
    /// hits).
    pub(super) fn check_memory(&self, scene: &PreparedScene, run_bytes: u64) -> Result<(), Error> {
        let needed = scene_device_bytes(scene) + run_bytes;
        let available = self.info.device_local_bytes;
        if available > 0 && needed > available {
            return Err(Error::TooLargeForDevice(format!(
                "the scene is too large for {}: its buffers need {}, the device has {} of device-local memory",
                self.info.name,
                human_bytes(needed),
                human_bytes(available)
            )));
        }
        Ok(())
    }

    /// Workgroups a one-dimensional dispatch over a list covers at most: the device's
    /// `maxComputeWorkGroupCount[0]`, and no more than [`MAX_DISPATCH_GROUPS`].
    pub(super) fn dispatch_groups(&self) -> u32 {
        self.info.max_compute_work_group_count[0].min(MAX_DISPATCH_GROUPS)
    }
}
