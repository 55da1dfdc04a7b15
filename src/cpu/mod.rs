//! The CPU reference renderer: the same arrays, rays and shading as the GPU kernel
//! (`shaders/render.comp`), run over image rows with rayon.

pub mod binary;
pub mod bvh8;
pub mod packet;
pub mod sampling;
pub mod shading;
pub mod simd;
pub mod texture;
pub mod traverse;

#[cfg(test)]
mod tests;

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use glam::Vec3;
use rayon::prelude::*;

use crate::RenderStats;
use crate::abi::{Aov, GpuRay, GpuRayHit, HitKind, PROJECTION_ORTHOGRAPHIC, Query, Walk};
use crate::image_io::Image;
use crate::prepare::PreparedScene;
use sampling::pixel_sample_offset;
use traverse::Ray;

/// The primary ray through pixel `(x, y)` at sub-pixel offset `(sx, sy)` in `[0, 1)`,
/// as `GpuFrame` documents it, starting at the camera's near distance along the view axis
/// (it ends at [`shading::camera_t_max`]).
pub fn primary_ray(scene: &PreparedScene, x: u32, y: u32, sx: f32, sy: f32) -> Ray {
    let f = &scene.frame;
    let px = 2.0 * (x as f32 + sx) / f.width as f32 - 1.0;
    let py = 1.0 - 2.0 * (y as f32 + sy) / f.height as f32;
    let eye = Vec3::from(f.eye);
    let forward = Vec3::from(f.forward);
    let offset = px * Vec3::from(f.right) + py * Vec3::from(f.up);
    if f.projection == PROJECTION_ORTHOGRAPHIC {
        Ray {
            origin: eye + offset + f.near * forward,
            direction: forward,
        }
    } else {
        let direction = (forward + offset).normalize();
        let origin = if f.near > 0.0 {
            eye + direction * (f.near / direction.dot(forward))
        } else {
            eye
        };
        Ray { origin, direction }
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

/// The colours of the pixels `x0..x0 + out.len()` of row `y`, each the mean over its
/// samples. The camera rays of neighbouring pixels are traced together in packets of
/// eight pixels aligned to the frame, not to the span: a pixel shares its packet with the
/// same neighbours in a crop as in the whole frame, so tiles match the whole render bit
/// for bit even where two surfaces are hit at the same distance.
pub fn render_span(
    scene: &PreparedScene,
    vertex_colors: &[[Vec3; 2]],
    x0: u32,
    y: u32,
    out: &mut [Vec3],
) {
    const LANES: u32 = packet::LANES as u32;
    let spp = scene.frame.spp;
    let x_end = x0 + out.len() as u32;
    out.fill(Vec3::ZERO);
    for x_first in (x0 / LANES * LANES..x_end).step_by(packet::LANES) {
        let lanes = LANES.min(scene.frame.width - x_first) as usize;
        for sample in 0..spp {
            // Lanes past `lanes` are never read.
            let mut rays = [Ray {
                origin: Vec3::ZERO,
                direction: Vec3::X,
            }; packet::LANES];
            for (i, ray) in rays.iter_mut().enumerate().take(lanes) {
                let x = x_first + i as u32;
                let (sx, sy) = pixel_sample_offset(y * scene.frame.width + x, sample, spp);
                *ray = primary_ray(scene, x, y, sx, sy);
            }
            let rays = &rays[..lanes];
            let t_max: [f32; packet::LANES] =
                std::array::from_fn(|i| shading::camera_t_max(scene, &rays[i.min(lanes - 1)]));
            let hits = packet::closest_hit(scene, rays, &t_max[..lanes]);
            for (i, (ray, hit)) in rays.iter().zip(hits).enumerate() {
                let x = x_first + i as u32;
                if (x0..x_end).contains(&x) {
                    let pixel_index = y * scene.frame.width + x;
                    out[(x - x0) as usize] +=
                        shading::trace_from(scene, *ray, hit, vertex_colors, pixel_index, sample);
                }
            }
        }
    }
    for value in out {
        *value /= spp as f32;
    }
}

/// The crop of the frame, each row `y` (in whole-frame coordinates) computed by
/// `row(x0, y, pixels)`, rows in parallel; `progress` is told after each row.
fn render_crop(
    scene: &PreparedScene,
    progress: &(dyn Fn(u64) + Sync),
    row: impl Fn(u32, u32, &mut [Vec3]) + Sync,
) -> Image {
    let crop = scene.crop;
    let (width, height) = (crop.width(), crop.height());
    let mut pixels = vec![Vec3::ZERO; width as usize * height as usize];
    let rows_done = AtomicU64::new(0);
    pixels
        .par_chunks_mut(width as usize)
        .enumerate()
        .for_each(|(row_index, pixels)| {
            row(crop.x0, crop.y0 + row_index as u32, pixels);
            progress(rows_done.fetch_add(1, Ordering::Relaxed) + 1);
        });
    Image {
        width,
        height,
        pixels,
    }
}

/// Renders an output beside the image ([`Aov`], not [`Aov::Color`]) of the frame (or its
/// crop) from the pixel-centre camera rays, as the GPU kernel does.
pub fn render_aov(scene: &PreparedScene, aov: Aov) -> Image {
    render_crop(scene, &|_| {}, |x0, y, row| {
        for (x, value) in (x0..).zip(row) {
            let ray = primary_ray(scene, x, y, 0.5, 0.5);
            *value = shading::aov_value(scene, &ray, aov, y * scene.width() + x);
        }
    })
}

/// Renders the frame (or its crop: the image then holds only the crop's pixels, each
/// computed exactly as in the whole frame). `progress` is told after each row.
pub fn render(scene: &PreparedScene, progress: &(dyn Fn(u64) + Sync)) -> (Image, RenderStats) {
    let start = Instant::now();
    let vertex_colors = vertex_pass(scene);
    let image = render_crop(scene, progress, |x0, y, row| {
        render_span(scene, &vertex_colors, x0, y, row)
    });
    let stats = RenderStats {
        seconds: start.elapsed().as_secs_f64(),
        gpu_seconds: None,
        primary_rays: image.width as u64 * image.height as u64 * scene.frame.spp as u64,
    };
    (image, stats)
}

/// The CPU backend on a list of rays: closest hit or any hit, in packets of consecutive
/// rays, in parallel.
pub fn trace(scene: &PreparedScene, rays: &[GpuRay], query: Query) -> Vec<GpuRayHit> {
    let mut hits = vec![GpuRayHit::default(); rays.len()];
    trace_into(scene, rays, query, &mut hits);
    hits
}

/// [`trace`] into `hits`, one for each ray: the timed runs reuse one buffer, as a
/// caller tracing batch after batch would, so that they do not measure the kernel
/// zeroing a fresh allocation's pages.
pub fn trace_into(scene: &PreparedScene, rays: &[GpuRay], query: Query, hits: &mut [GpuRayHit]) {
    assert_eq!(hits.len(), rays.len(), "one hit for each ray");
    hits.par_chunks_mut(packet::LANES)
        .zip(rays.par_chunks(packet::LANES))
        .for_each(|(out, rays)| {
            // Built whole, lanes past the last ray repeating it, rather than filled in
            // over a default: the default's small stores then stall the wide loads
            // that copy the rays.
            let ray = |i: usize| &rays[i.min(rays.len() - 1)];
            let t_max: [f32; packet::LANES] = std::array::from_fn(|i| ray(i).t_max);
            let packet_rays: [Ray; packet::LANES] = std::array::from_fn(|i| Ray {
                origin: Vec3::from(ray(i).origin),
                direction: Vec3::from(ray(i).direction),
            });
            let (rays, t_max) = (&packet_rays[..rays.len()], &t_max[..rays.len()]);
            if query == Query::Any {
                let blocked = packet::any_hit(scene, rays, t_max);
                for (i, out) in out.iter_mut().enumerate() {
                    // The whole hit, as the GPU writes it: the buffer may hold another
                    // run's closest hits.
                    *out = GpuRayHit {
                        t: 0.0,
                        kind: (blocked >> i) & 1,
                        index: 0,
                        walk: Walk::Cpu.code(),
                    };
                }
            } else {
                let found = packet::closest_hit(scene, rays, t_max);
                for (out, hit) in out.iter_mut().zip(found) {
                    let index = if hit.kind == HitKind::Triangle {
                        scene.triangles[hit.index as usize].scene_index
                    } else {
                        hit.index
                    };
                    *out = GpuRayHit {
                        t: hit.t,
                        kind: hit.kind.code(),
                        index,
                        walk: Walk::Cpu.code(),
                    };
                }
            }
        });
}
