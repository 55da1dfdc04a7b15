//! The CPU reference renderer: the same arrays, rays and shading as the GPU kernel
//! (`shaders/render.comp`), run over image rows with rayon.

pub mod traverse;

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use glam::Vec3;
use rayon::prelude::*;

use crate::RenderStats;
use crate::image_io::Image;
use crate::layout::PROJECTION_ORTHOGRAPHIC;
use crate::prepared::PreparedScene;
use crate::sampling::pixel_sample_offset;
use crate::shading;
use traverse::Ray;

/// The primary ray through pixel `(x, y)` at sub-pixel offset `(sx, sy)` in `[0, 1)`,
/// as `GpuFrame` documents it.
pub fn primary_ray(scene: &PreparedScene, x: u32, y: u32, sx: f32, sy: f32) -> Ray {
    let f = &scene.frame;
    let px = 2.0 * (x as f32 + sx) / f.width as f32 - 1.0;
    let py = 1.0 - 2.0 * (y as f32 + sy) / f.height as f32;
    let eye = Vec3::from(f.eye);
    let forward = Vec3::from(f.forward);
    let offset = px * Vec3::from(f.right) + py * Vec3::from(f.up);
    if f.projection == PROJECTION_ORTHOGRAPHIC {
        Ray {
            origin: eye + offset,
            direction: forward,
        }
    } else {
        Ray {
            origin: eye,
            direction: (forward + offset).normalize(),
        }
    }
}

/// The Gouraud pass: front and back colours of every vertex of a Gouraud-shaded mesh.
/// Empty when there is none.
pub fn vertex_pass(scene: &PreparedScene) -> Vec<[Vec3; 2]> {
    if !scene.has_gouraud() {
        return Vec::new();
    }
    (0..scene.vertices.len())
        .into_par_iter()
        .map(|i| shading::vertex_colors(scene, i))
        .collect()
}

/// The colour of pixel `(x, y)`: the mean over its samples.
pub fn render_pixel(scene: &PreparedScene, vertex_colors: &[[Vec3; 2]], x: u32, y: u32) -> Vec3 {
    let spp = scene.frame.spp;
    let pixel_index = y * scene.frame.width + x;
    let mut sum = Vec3::ZERO;
    for sample in 0..spp {
        let (sx, sy) = pixel_sample_offset(pixel_index, sample, spp);
        let ray = primary_ray(scene, x, y, sx, sy);
        sum += shading::trace(scene, ray, vertex_colors, pixel_index, sample);
    }
    sum / spp as f32
}

/// The crop of the frame, each pixel `(x, y)` (in whole-frame coordinates) computed by
/// `pixel`, rows in parallel; `progress` is told after each row.
fn render_crop(
    scene: &PreparedScene,
    progress: &(dyn Fn(u64) + Sync),
    pixel: impl Fn(u32, u32) -> Vec3 + Sync,
) -> Image {
    let crop = scene.crop;
    let (width, height) = (crop.width(), crop.height());
    let mut pixels = vec![Vec3::ZERO; width as usize * height as usize];
    let rows_done = AtomicU64::new(0);
    pixels
        .par_chunks_mut(width as usize)
        .enumerate()
        .for_each(|(row_index, row)| {
            let y = crop.y0 + row_index as u32;
            for (column, value) in row.iter_mut().enumerate() {
                *value = pixel(crop.x0 + column as u32, y);
            }
            progress(rows_done.fetch_add(1, Ordering::Relaxed) + 1);
        });
    Image {
        width,
        height,
        pixels,
    }
}

/// Renders one of the `AOV_*` outputs of the frame (or its crop) from the pixel-centre
/// camera rays, as the GPU kernel does.
pub fn render_aov(scene: &PreparedScene, aov: u32) -> Image {
    render_crop(scene, &|_| {}, |x, y| {
        let ray = primary_ray(scene, x, y, 0.5, 0.5);
        shading::aov_value(scene, &ray, aov, y * scene.width() + x)
    })
}

/// Renders the frame (or its crop: the image then holds only the crop's pixels, each
/// computed exactly as in the whole frame). `progress` is told after each row.
pub fn render(scene: &PreparedScene, progress: &(dyn Fn(u64) + Sync)) -> (Image, RenderStats) {
    let start = Instant::now();
    let vertex_colors = vertex_pass(scene);
    let image = render_crop(scene, progress, |x, y| {
        render_pixel(scene, &vertex_colors, x, y)
    });
    let stats = RenderStats {
        seconds: start.elapsed().as_secs_f64(),
        gpu_seconds: None,
        primary_rays: image.width as u64 * image.height as u64 * scene.frame.spp as u64,
    };
    (image, stats)
}
