//! The settings of one render that are not part of the scene, and the limits they are
//! checked against before anything is allocated.

use crate::abi::MAX_RAY_DEPTH;
use crate::bvh::BvhPreset;
use crate::error::{Error, MemoryCap, MemoryEstimate, Setting};
use crate::scene::{BYTES_PER_TRIANGLE, Scene, ShadingMode};
use crate::units::human_bytes;

/// A rectangle of the frame, in pixels: columns `x0..x1`, rows `y0..y1`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Crop {
    pub x0: u32,
    pub y0: u32,
    pub x1: u32,
    pub y1: u32,
}

impl Crop {
    pub fn width(&self) -> u32 {
        self.x1 - self.x0
    }

    pub fn height(&self) -> u32 {
        self.y1 - self.y0
    }

    /// Tile `index` of `count`: the frame split into `count` bands of whole rows, band
    /// `i` covering rows `floor(i·H/count)` to `floor((i+1)·H/count)`.
    pub fn tile(index: u32, count: u32, width: u32, height: u32) -> Result<Crop, Error> {
        if count == 0 || index >= count || count > height {
            return Err(Error::setting(
                Setting::Tile,
                format!(
                    "{index}/{count}: needs {index} < {count} and {count} at most the {height} rows"
                ),
            ));
        }
        let row = |i: u32| (i as u64 * height as u64 / count as u64) as u32;
        Ok(Crop {
            x0: 0,
            y0: row(index),
            x1: width,
            y1: row(index + 1),
        })
    }
}

/// Settings of one render that are not part of the scene.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RenderOptions {
    /// Overrides the scene's image width.
    pub width: Option<u32>,
    /// Overrides the scene's image height.
    pub height: Option<u32>,
    /// Shades every mesh this way, whatever the scene says.
    pub shading: Option<ShadingMode>,
    /// Samples per pixel; `None` or 1 traces one ray through each pixel centre.
    pub spp: Option<u32>,
    /// Overrides the scene's `max_depth` of reflected and refracted rays.
    pub max_depth: Option<u32>,
    /// Renders only this part of the frame (pixels keep their place in the whole frame,
    /// so tiles put together equal the whole render).
    pub crop: Option<Crop>,
    /// Refuse, before allocating, a frame buffer and BVH estimated to need more host
    /// memory than this many bytes.
    pub max_memory: Option<u64>,
    pub bvh_preset: BvhPreset,
    /// Only the GPU traces this scene: the CPU's eight-wide tree is not built, which
    /// saves its memory and its build. CPU traversals still work, through the binary
    /// tree.
    pub gpu_only: bool,
    /// Only the CPU traces this scene: the GPU's wide tree is not built, which saves its
    /// collapse and its memory. The GPU backend refuses such a scene.
    pub cpu_only: bool,
}

/// Host bytes a pixel of the frame takes: the linear buffer (12), the GPU read-back
/// (16) and the encoded image (up to 8).
pub const FRAME_BYTES_PER_PIXEL: u64 = 36;
/// Host bytes a texel takes once prepared: the RGBA copy both backends read.
pub const PREPARED_BYTES_PER_TEXEL: u64 = 16;

/// Largest frame buffer, in pixels, any backend accepts (a 32k × 32k image).
pub const MAX_PIXELS: u64 = 1 << 30;
/// Largest sample count per pixel.
pub const MAX_SPP: u32 = 1 << 16;

/// The settings a render runs with: the options' overrides applied to the scene's own,
/// each checked.
pub(super) struct Settings {
    pub width: u32,
    pub height: u32,
    pub spp: u32,
    pub max_depth: u32,
    pub crop: Crop,
}

impl Settings {
    pub fn of(scene: &Scene, options: &RenderOptions) -> Result<Settings, Error> {
        let width = options.width.unwrap_or(scene.width);
        let height = options.height.unwrap_or(scene.height);
        check_frame_size(width, height)?;
        let spp = options.spp.unwrap_or(1);
        let max_depth = options.max_depth.unwrap_or(scene.render.max_depth);
        let full = Crop {
            x0: 0,
            y0: 0,
            x1: width,
            y1: height,
        };
        let crop = options.crop.unwrap_or(full);
        if crop.x0 >= crop.x1 || crop.y0 >= crop.y1 || crop.x1 > width || crop.y1 > height {
            return Err(Error::setting(
                Setting::Crop,
                format!(
                    "{},{},{},{} must be a non-empty rectangle inside the {width}x{height} frame",
                    crop.x0, crop.y0, crop.x1, crop.y1
                ),
            ));
        }
        if max_depth > MAX_RAY_DEPTH {
            return Err(Error::setting(
                Setting::MaxDepth,
                format!("{max_depth} is more than {MAX_RAY_DEPTH}"),
            ));
        }
        if spp == 0 || spp > MAX_SPP {
            return Err(Error::setting(
                Setting::Spp,
                format!("{spp} must be between 1 and {MAX_SPP}"),
            ));
        }

        let pixels = crop.width() as u64 * crop.height() as u64;
        let estimate = MemoryEstimate {
            frame_bytes: pixels * FRAME_BYTES_PER_PIXEL,
            pixels,
            bvh_bytes: scene.triangle_count() as u64 * BYTES_PER_TRIANGLE,
            triangles: scene.triangle_count() as u64,
            texture_bytes: scene.texel_count() * PREPARED_BYTES_PER_TEXEL,
            texels: scene.texel_count(),
        };
        let (limit, cap) = match (options.max_memory, crate::memory::available()) {
            (Some(set), Some(free)) if free < set => (Some(free), MemoryCap::Available),
            (Some(set), _) => (Some(set), MemoryCap::MaxMemory),
            (None, free) => (free, MemoryCap::Available),
        };
        if let Some(limit) = limit.filter(|&l| estimate.total() > l) {
            return Err(Error::MemoryLimit {
                estimate,
                limit,
                cap,
            });
        }
        Ok(Settings {
            width,
            height,
            spp,
            max_depth,
            crop,
        })
    }
}

/// Refuses sizes that are zero or whose frame buffer cannot be allocated.
pub fn check_frame_size(width: u32, height: u32) -> Result<(), Error> {
    if width == 0 || height == 0 {
        return Err(Error::Parameter(format!(
            "image size {width}x{height}: width and height must be at least 1"
        )));
    }
    let pixels = width as u64 * height as u64;
    if pixels > MAX_PIXELS {
        return Err(Error::Parameter(format!(
            "image size {width}x{height} is {pixels} pixels, more than the {MAX_PIXELS} supported"
        )));
    }
    // The linear frame buffer (12 bytes a pixel) and the encoded image (up to 8).
    let bytes = pixels * 20;
    if let Some(available) = crate::memory::available().filter(|&a| bytes > a) {
        return Err(Error::Parameter(format!(
            "image size {width}x{height} needs {} of frame buffer, more than the {} of memory available",
            human_bytes(bytes),
            human_bytes(available)
        )));
    }
    Ok(())
}
