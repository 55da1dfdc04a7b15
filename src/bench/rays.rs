//! The workloads' rays, made once on the host and handed to every backend, and their
//! export for another ray tracer.

use std::path::Path;

use glam::Vec3;
use rayon::prelude::*;

use super::Workload;
use crate::abi::{GpuRay, GpuRayHit, HitKind, Query};
use crate::cpu::sampling::pcg_hash;
use crate::cpu::shading;
use crate::cpu::traverse::{self, Ray};
use crate::error::Error;
use crate::prepare::PreparedScene;

/// Width and height of the pixel blocks the camera rays are listed in.
pub const PRIMARY_BLOCK: (u32, u32) = (4, 2);

/// Camera rays through the pixel centres, listed block by block: 4 × 2 pixel blocks in
/// rows of blocks, each block's pixels in rows (blocks are cut short at the right and
/// bottom edges). Eight consecutive rays then cover a compact patch of the image.
pub fn primary_rays(scene: &PreparedScene) -> Vec<GpuRay> {
    primary_pixels(scene.width(), scene.height())
        .into_par_iter()
        .map(|(x, y)| {
            let ray = crate::cpu::primary_ray(scene, x, y, 0.5, 0.5);
            gpu_ray(&ray, f32::INFINITY)
        })
        .collect()
}

/// The pixels of a `width × height` frame in the order of [`primary_rays`].
pub fn primary_pixels(width: u32, height: u32) -> Vec<(u32, u32)> {
    let (bw, bh) = PRIMARY_BLOCK;
    let mut pixels = Vec::with_capacity(width as usize * height as usize);
    for by in (0..height).step_by(bh as usize) {
        for bx in (0..width).step_by(bw as usize) {
            for y in by..(by + bh).min(height) {
                for x in bx..(bx + bw).min(width) {
                    pixels.push((x, y));
                }
            }
        }
    }
    pixels
}

/// For every closest hit of `rays`, one shadow ray to each light: all the rays to the
/// first light in the order of the hits, then all the rays to the second, and so on.
pub fn shadow_rays(scene: &PreparedScene, rays: &[GpuRay], hits: &[GpuRayHit]) -> Vec<GpuRay> {
    // The hits name triangles in scene order; the surface is found from the leaf slot.
    let mut slot_of = vec![0u32; scene.triangle_indices.len()];
    for (slot, t) in scene.triangles.iter().enumerate() {
        slot_of[t.scene_index as usize] = slot as u32;
    }
    // Each hit point lifted off the renderer's own surface: its geometric normal on the
    // camera's side.
    let points: Vec<(Vec3, Vec3)> = rays
        .par_iter()
        .zip(hits)
        .filter(|(_, h)| h.kind != HitKind::None.code())
        .map(|(r, h)| {
            let ray = Ray {
                origin: Vec3::from(r.origin),
                direction: Vec3::from(r.direction),
            };
            let p = ray.origin + h.t * ray.direction;
            let kind = HitKind::from_code(h.kind).unwrap_or(HitKind::None);
            let hit = traverse::Hit {
                t: h.t,
                kind,
                index: if kind == HitKind::Triangle {
                    slot_of[h.index as usize]
                } else {
                    h.index
                },
                u: 0.0,
                v: 0.0,
            };
            let n = shading::surface_at(scene, &ray, &hit, &[]).offset_normal;
            (p, p + n * shading::shadow_offset(p))
        })
        .collect();
    scene
        .lights
        .par_iter()
        .flat_map(|light| {
            points.par_iter().map(move |&(p, origin)| {
                let (l, distance, _) = shading::light_geometry(light, p);
                GpuRay {
                    origin: origin.into(),
                    t_max: distance,
                    direction: l.into(),
                    _pad: 0,
                }
            })
        })
        .collect()
}

/// `count` rays from a fixed seed: origins uniform in `bounds` (min, max), directions
/// uniform on the unit sphere.
pub fn random_rays(bounds: (Vec3, Vec3), count: u32) -> Vec<GpuRay> {
    let (min, max) = bounds;
    (0..count)
        .into_par_iter()
        .map(|i| {
            let u = |d: u32| {
                (pcg_hash(i.wrapping_mul(5).wrapping_add(d) ^ 0x9e37_79b9) >> 8) as f32
                    / 16_777_216.0
            };
            let origin = min + (max - min) * Vec3::new(u(0), u(1), u(2));
            let z = 1.0 - 2.0 * u(3);
            let phi = std::f32::consts::TAU * u(4);
            let r = (1.0 - z * z).max(0.0).sqrt();
            let direction = Vec3::new(r * phi.cos(), r * phi.sin(), z).normalize();
            GpuRay {
                origin: origin.into(),
                t_max: f32::INFINITY,
                direction: direction.into(),
                _pad: 0,
            }
        })
        .collect()
}

fn gpu_ray(ray: &Ray, t_max: f32) -> GpuRay {
    GpuRay {
        origin: ray.origin.into(),
        t_max,
        direction: ray.direction.into(),
        _pad: 0,
    }
}

/// Everything one (scene, backend) needs: the prepared scene and its workloads' rays.
pub struct BenchScene<'a> {
    pub name: String,
    pub scene: &'a PreparedScene,
    pub primary: Vec<GpuRay>,
    pub shadow: Vec<GpuRay>,
    pub random: Vec<GpuRay>,
    /// Share of the primary rays that hit something (the render workload's hit rate).
    pub primary_hit_rate: f64,
}

impl<'a> BenchScene<'a> {
    /// Generates the rays of every workload (the shadow rays from the CPU's primary hits).
    pub fn new(
        name: String,
        scene: &'a PreparedScene,
        bounds: (Vec3, Vec3),
        random_rays_count: u32,
    ) -> Self {
        let primary = primary_rays(scene);
        let hits = crate::cpu::trace(scene, &primary, Query::Closest);
        let shadow = shadow_rays(scene, &primary, &hits);
        let random = random_rays(bounds, random_rays_count);
        let primary_hit_rate = hits
            .iter()
            .filter(|h| h.kind != HitKind::None.code())
            .count() as f64
            / hits.len().max(1) as f64;
        BenchScene {
            name,
            scene,
            primary,
            shadow,
            random,
            primary_hit_rate,
        }
    }

    pub(super) fn rays(&self, workload: Workload) -> (&[GpuRay], Query) {
        match workload {
            Workload::Primary => (&self.primary, Query::Closest),
            Workload::Shadow => (&self.shadow, Query::Any),
            Workload::Random => (&self.random, Query::Closest),
            Workload::Render => (&[], Query::Closest),
        }
    }
}

/// The `schema` field of the manifest [`export_rays`] writes.
pub const RAYS_SCHEMA: &str = "specula-rays";

/// Writes what another ray tracer needs to trace this scene's primary, shadow and random
/// workloads and check its hits against ours, into `dir` (created if missing):
///
/// - `triangles.f32`: every triangle in scene order, nine little-endian `f32` each (the
///   three corners' x, y, z in world space); a hit's `index` counts in this order;
/// - `<workload>.rays`: the workload's rays, 32 bytes each in the [`GpuRay`] layout;
/// - `<workload>.hits`: the CPU backend's hit for each ray, 16 bytes each in the
///   [`GpuRayHit`] layout (`kind` 0 for none; for closest-hit workloads 1 and the
///   triangle's `index` at distance `t`, for the shadow workload 1 for blocked);
/// - `manifest.json`: the scene, the counts and each workload's query and hit rate.
///
/// Triangles only: a scene with spheres or planes is refused, since another tracer would
/// not see them.
pub fn export_rays(bench: &BenchScene, dir: &Path) -> Result<(), Error> {
    let scene = bench.scene;
    if !scene.spheres.is_empty() || !scene.planes.is_empty() {
        let count = |n: usize, what: &str| format!("{n} {what}{}", if n == 1 { "" } else { "s" });
        return Err(Error::Parameter(format!(
            "{}: the ray export carries triangles only, and the scene has {} and {}",
            bench.name,
            count(scene.spheres.len(), "sphere"),
            count(scene.planes.len(), "plane")
        )));
    }
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let write =
        |name: &str, bytes: &[u8]| crate::image_io::write_atomically(&dir.join(name), bytes);
    let corners: Vec<[[f32; 3]; 3]> = scene
        .triangle_indices
        .iter()
        .map(|t| t.vertices.map(|v| scene.vertices[v as usize].position))
        .collect();
    write("triangles.f32", bytemuck::cast_slice(&corners))?;
    let mut workloads = serde_json::Map::new();
    for workload in [Workload::Primary, Workload::Shadow, Workload::Random] {
        let (rays, query) = bench.rays(workload);
        let hits = crate::cpu::trace(scene, rays, query);
        let name = workload.name();
        write(&format!("{name}.rays"), bytemuck::cast_slice(rays))?;
        write(&format!("{name}.hits"), bytemuck::cast_slice(&hits))?;
        let hit_count = hits
            .iter()
            .filter(|h| h.kind != HitKind::None.code())
            .count();
        workloads.insert(
            name.to_string(),
            serde_json::json!({
                "rays": rays.len(),
                "query": if query == Query::Any { "any" } else { "closest" },
                "hit_rate": hit_count as f64 / rays.len().max(1) as f64,
            }),
        );
    }
    let manifest = serde_json::json!({
        "schema": RAYS_SCHEMA,
        "version": 1,
        "scene": bench.name,
        "width": scene.width(),
        "height": scene.height(),
        "triangles": corners.len(),
        "bvh_preset": scene.bvh_preset.name(),
        "workloads": workloads,
    });
    let text = serde_json::to_string_pretty(&manifest).expect("a JSON value serializes");
    write("manifest.json", text.as_bytes())
}
