//! The benchmark harness behind `specula bench`: workloads defined so that another ray
//! tracer can reproduce them, run on both backends with exactly the same rays.
//!
//! - `primary`: one closest-hit ray per pixel through the pixel centre from the scene
//!   camera, listed in 4 × 2 pixel blocks; no shading.
//! - `shadow`: for every primary hit, one any-hit ray to each light (from the hit point
//!   lifted off the surface as the renderer does, up to the light's distance), grouped
//!   by light.
//! - `random`: `rays` rays (2^20 by default) with origins uniform in the scene's bounding
//!   box and directions uniform on the sphere, from a fixed seed; closest hit.
//! - `render`: the whole frame as `specula render` makes it, shading included; its ray
//!   count is the camera rays.
//!
//! The rays are generated once on the host and handed to both backends, so a GPU/CPU
//! ratio compares traversal and nothing else.

use std::path::{Path, PathBuf};
use std::time::Instant;

use glam::Vec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::cpu::packet;
use crate::cpu::traverse::{self, HIT_NONE, HIT_TRIANGLE, Ray};
use crate::error::Error;
use crate::gpu::Renderer;
use crate::layout::{GpuRay, GpuRayHit, TRACE_ANY, TRACE_CLOSEST};
use crate::prepared::PreparedScene;
use crate::sampling::pcg_hash;
use crate::shading;

/// The JSON file's `schema` field.
pub const SCHEMA: &str = "specula-bench";
/// The JSON file's `version` field; bumped when a field changes meaning.
pub const SCHEMA_VERSION: u32 = 1;

/// A benchmark workload (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Workload {
    Primary,
    Shadow,
    Random,
    Render,
}

impl Workload {
    /// The name the CLI, the JSON and the table use.
    pub fn name(self) -> &'static str {
        match self {
            Workload::Primary => "primary",
            Workload::Shadow => "shadow",
            Workload::Random => "random",
            Workload::Render => "render",
        }
    }
}

/// Which backend a row ran on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BenchBackend {
    Cpu,
    Gpu,
}

/// One measured (scene, backend, workload).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BenchRow {
    pub scene: String,
    pub backend: BenchBackend,
    pub workload: Workload,
    /// Device name (GPU) or processor model and thread count (CPU).
    pub device: String,
    pub driver: String,
    pub width: u32,
    pub height: u32,
    pub triangles: u64,
    pub rays: u64,
    pub bvh_preset: String,
    pub bvh_build_seconds: f64,
    /// Over the runs after warm-up: device time from timestamp queries on the GPU, wall
    /// time of the traversal (rays already in memory) on the CPU.
    pub median_seconds: f64,
    pub min_seconds: f64,
    pub max_seconds: f64,
    /// GPU only: median wall time including upload and read-back.
    pub wall_median_seconds: Option<f64>,
    /// `rays / median_seconds / 10^6`.
    pub mrays_per_second: f64,
    /// Share of rays that hit something (any-hit: that are blocked).
    pub hit_rate: f64,
    /// Peak resident set of the process while the row ran.
    pub peak_rss_bytes: u64,
    /// GPU only: bytes of device buffers the row allocated.
    pub device_bytes: Option<u64>,
}

/// A whole `specula bench` run, as written by `--json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BenchReport {
    pub schema: String,
    pub version: u32,
    pub rows: Vec<BenchRow>,
}

/// How to run the benchmark.
#[derive(Clone, Debug)]
pub struct BenchOptions {
    pub runs: u32,
    pub warmup: u32,
    /// Rays of the `random` workload.
    pub random_rays: u32,
}

/// The scenes benchmarked when none are named: the built-in default and the sample
/// models committed with the sources (where the sources are still there).
pub fn default_scenes() -> Vec<PathBuf> {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let mut scenes = vec![PathBuf::from("default")];
    for name in [
        "Box/Box.gltf",
        "Duck/Duck.gltf",
        "Lights/LightsSpot.gltf",
        "FlightHelmet/FlightHelmet.gltf",
        "MetalRoughSpheresNoTextures/MetalRoughSpheresNoTextures.gltf",
    ] {
        let path = data.join(name);
        if path.exists() {
            scenes.push(path);
        }
    }
    scenes
}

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
        .filter(|(_, h)| h.kind != HIT_NONE)
        .map(|(r, h)| {
            let ray = Ray {
                origin: Vec3::from(r.origin),
                direction: Vec3::from(r.direction),
            };
            let p = ray.origin + h.t * ray.direction;
            let hit = traverse::Hit {
                t: h.t,
                kind: h.kind,
                index: if h.kind == HIT_TRIANGLE {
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

/// The CPU backend on a list of rays: closest hit or any hit, in packets of consecutive
/// rays, in parallel.
pub fn cpu_trace(scene: &PreparedScene, rays: &[GpuRay], mode: u32) -> Vec<GpuRayHit> {
    let mut hits = vec![GpuRayHit::default(); rays.len()];
    cpu_trace_into(scene, rays, mode, &mut hits);
    hits
}

/// [`cpu_trace`] into `hits`, one for each ray: the timed runs reuse one buffer, as a
/// caller tracing batch after batch would, so that they do not measure the kernel
/// zeroing a fresh allocation's pages.
pub fn cpu_trace_into(scene: &PreparedScene, rays: &[GpuRay], mode: u32, hits: &mut [GpuRayHit]) {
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
            if mode == TRACE_ANY {
                let blocked = packet::any_hit(scene, rays, t_max);
                for (i, out) in out.iter_mut().enumerate() {
                    // The whole hit, as the GPU writes it: the buffer may hold another
                    // run's closest hits.
                    *out = GpuRayHit {
                        t: 0.0,
                        kind: (blocked >> i) & 1,
                        index: 0,
                        walk: 0,
                    };
                }
            } else {
                let found = packet::closest_hit(scene, rays, t_max);
                for (out, hit) in out.iter_mut().zip(found) {
                    let index = if hit.kind == HIT_TRIANGLE {
                        scene.triangles[hit.index as usize].scene_index
                    } else {
                        hit.index
                    };
                    *out = GpuRayHit {
                        t: hit.t,
                        kind: hit.kind,
                        index,
                        walk: 0,
                    };
                }
            }
        });
}

/// Peak resident set since the last [`reset_peak_rss`], from `/proc/self/status`.
pub fn peak_rss_bytes() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
            line.split_whitespace().nth(1)?.parse::<u64>().ok()
        })
        .map_or(0, |kib| kib * 1024)
}

/// Resets the kernel's peak-RSS mark (Linux `clear_refs` 5), where allowed.
pub fn reset_peak_rss() {
    let _ = std::fs::write("/proc/self/clear_refs", "5");
}

/// The processor's model name and the renderer's thread count.
pub fn cpu_description() -> String {
    let model = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    format!(
        "{model}, {} threads, {}",
        rayon::current_num_threads(),
        crate::cpu::simd::name(crate::cpu::simd::level())
    )
}

/// Median, min and max of `times`.
pub fn summarize(times: &mut [f64]) -> (f64, f64, f64) {
    if times.is_empty() {
        return (0.0, 0.0, 0.0);
    }
    times.sort_by(f64::total_cmp);
    let n = times.len();
    let median = if n % 2 == 1 {
        times[n / 2]
    } else {
        0.5 * (times[n / 2 - 1] + times[n / 2])
    };
    (median, times[0], times[n - 1])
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
        let hits = cpu_trace(scene, &primary, TRACE_CLOSEST);
        let shadow = shadow_rays(scene, &primary, &hits);
        let random = random_rays(bounds, random_rays_count);
        let primary_hit_rate =
            hits.iter().filter(|h| h.kind != HIT_NONE).count() as f64 / hits.len().max(1) as f64;
        BenchScene {
            name,
            scene,
            primary,
            shadow,
            random,
            primary_hit_rate,
        }
    }

    fn rays(&self, workload: Workload) -> (&[GpuRay], u32) {
        match workload {
            Workload::Primary => (&self.primary, TRACE_CLOSEST),
            Workload::Shadow => (&self.shadow, TRACE_ANY),
            Workload::Random => (&self.random, TRACE_CLOSEST),
            Workload::Render => (&[], TRACE_CLOSEST),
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
        let (rays, mode) = bench.rays(workload);
        let hits = cpu_trace(scene, rays, mode);
        let name = workload.name();
        write(&format!("{name}.rays"), bytemuck::cast_slice(rays))?;
        write(&format!("{name}.hits"), bytemuck::cast_slice(&hits))?;
        let hit_count = hits.iter().filter(|h| h.kind != HIT_NONE).count();
        workloads.insert(
            name.to_string(),
            serde_json::json!({
                "rays": rays.len(),
                "query": if mode == TRACE_ANY { "any" } else { "closest" },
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

/// Runs one workload on one backend (`gpu` is `Some` for the GPU backend).
pub fn run_row(
    bench: &BenchScene,
    workload: Workload,
    gpu: Option<&mut Renderer>,
    options: &BenchOptions,
) -> Result<BenchRow, Error> {
    let scene = bench.scene;
    reset_peak_rss();
    let (rays, mode) = bench.rays(workload);
    let ray_count = if workload == Workload::Render {
        scene.width() as u64 * scene.height() as u64 * scene.frame.spp as u64
    } else {
        rays.len() as u64
    };
    let mut times = Vec::new();
    let mut walls = Vec::new();
    let mut hit_count = 0u64;
    let backend = if gpu.is_some() {
        BenchBackend::Gpu
    } else {
        BenchBackend::Cpu
    };
    let (device, driver, device_bytes) = match &gpu {
        Some(r) => (
            r.context().info.name.clone(),
            r.context().info.driver.clone(),
            Some(Renderer::device_bytes(scene) + rays.len() as u64 * 48),
        ),
        None => (cpu_description(), "rayon".to_string(), None),
    };
    let mut gpu = gpu;
    let traces_on_cpu = gpu.is_none() && workload != Workload::Render;
    let mut cpu_hits = vec![GpuRayHit::default(); if traces_on_cpu { rays.len() } else { 0 }];
    for run in 0..options.warmup + options.runs {
        let (seconds, wall, hits) = match (&mut gpu, workload) {
            (Some(r), Workload::Render) => {
                let (_, stats) = r.render(scene)?;
                (
                    stats.gpu_seconds.unwrap_or(stats.seconds),
                    Some(stats.seconds),
                    None,
                )
            }
            (Some(r), _) => {
                let (hits, stats) = r.trace(scene, rays, mode)?;
                let count = hits.iter().filter(|h| h.kind != HIT_NONE).count() as u64;
                (
                    stats.gpu_seconds.unwrap_or(stats.wall_seconds),
                    Some(stats.wall_seconds),
                    Some(count),
                )
            }
            (None, Workload::Render) => {
                let (_, stats) = crate::cpu::render(scene, &|_| {});
                (stats.seconds, None, None)
            }
            (None, _) => {
                let start = Instant::now();
                cpu_trace_into(scene, rays, mode, &mut cpu_hits);
                let seconds = start.elapsed().as_secs_f64();
                let count = cpu_hits.iter().filter(|h| h.kind != HIT_NONE).count() as u64;
                (seconds, None, Some(count))
            }
        };
        if run >= options.warmup {
            times.push(seconds);
            walls.extend(wall);
        }
        if let Some(count) = hits {
            hit_count = count;
        }
    }
    let hit_rate = if workload == Workload::Render {
        bench.primary_hit_rate
    } else {
        hit_count as f64 / rays.len().max(1) as f64
    };
    let (median, min, max) = summarize(&mut times);
    let wall_median = (!walls.is_empty()).then(|| summarize(&mut walls).0);
    Ok(BenchRow {
        scene: bench.name.clone(),
        backend,
        workload,
        device,
        driver,
        width: scene.width(),
        height: scene.height(),
        triangles: scene.triangle_indices.len() as u64,
        rays: ray_count,
        bvh_preset: scene.bvh_preset.name().to_string(),
        bvh_build_seconds: scene
            .tree_build_time(backend == BenchBackend::Gpu)
            .as_secs_f64(),
        median_seconds: median,
        min_seconds: min,
        max_seconds: max,
        wall_median_seconds: wall_median,
        mrays_per_second: ray_count as f64 / median.max(1e-12) / 1e6,
        hit_rate,
        peak_rss_bytes: peak_rss_bytes(),
        device_bytes,
    })
}

/// The table `specula bench` prints.
pub fn format_table(rows: &[BenchRow]) -> String {
    let mut out = String::new();
    out.push_str(&format!(
        "{:<28} {:<4} {:<8} {:>9} {:>7} {:>9} {:>9} {:>9} {:>9} {:>9} {:>6} {:>8} {:>9}\n",
        "scene",
        "back",
        "workload",
        "rays",
        "bvh s",
        "median s",
        "min s",
        "max s",
        "wall s",
        "Mrays/s",
        "hit %",
        "RSS MiB",
        "dev MiB"
    ));
    for r in rows {
        let name = Path::new(&r.scene)
            .file_stem()
            .map_or(r.scene.clone(), |s| s.to_string_lossy().into_owned());
        out.push_str(&format!(
            "{:<28} {:<4} {:<8} {:>9} {:>7.3} {:>9.4} {:>9.4} {:>9.4} {:>9} {:>9.2} {:>6.1} {:>8.0} {:>9}\n",
            truncate(&name, 28),
            match r.backend {
                BenchBackend::Cpu => "cpu",
                BenchBackend::Gpu => "gpu",
            },
            r.workload.name(),
            r.rays,
            r.bvh_build_seconds,
            r.median_seconds,
            r.min_seconds,
            r.max_seconds,
            r.wall_median_seconds.map_or("-".to_string(), |w| format!("{w:.4}")),
            r.mrays_per_second,
            100.0 * r.hit_rate,
            r.peak_rss_bytes as f64 / (1 << 20) as f64,
            r.device_bytes
                .map_or("-".to_string(), |b| format!("{:.1}", b as f64 / (1 << 20) as f64)),
        ));
    }
    out
}

fn truncate(s: &str, n: usize) -> String {
    if s.chars().count() <= n {
        s.to_string()
    } else {
        s.chars().take(n).collect()
    }
}

/// Whether two rows measure the same thing: scene, backend, workload and frame size.
fn same_row(a: &BenchRow, b: &BenchRow) -> bool {
    a.scene == b.scene
        && a.backend == b.backend
        && a.workload == b.workload
        && (a.width, a.height) == (b.width, b.height)
}

/// [`same_row`] with the same BVH preset and ray count: runs of one measurement.
fn same_measurement(a: &BenchRow, b: &BenchRow) -> bool {
    same_row(a, b) && a.bvh_preset == b.bvh_preset && a.rays == b.rays
}

/// The best of several runs of the same benchmark: for each row, the run with the most
/// Mrays/s, its `min_seconds` the fastest single pass of all the runs. On a machine whose
/// speed drifts, comparing the best of runs that alternate between two builds says more
/// than one run of each. Rows of another BVH preset or ray count are another measurement
/// and stay apart.
pub fn best_of(reports: Vec<BenchReport>) -> BenchReport {
    let mut best: Vec<BenchRow> = Vec::new();
    for row in reports.into_iter().flat_map(|r| r.rows) {
        match best.iter_mut().find(|b| same_measurement(b, &row)) {
            Some(b) => {
                let fastest = b.min_seconds.min(row.min_seconds);
                if b.mrays_per_second < row.mrays_per_second {
                    *b = row;
                }
                b.min_seconds = fastest;
            }
            None => best.push(row),
        }
    }
    BenchReport {
        schema: SCHEMA.to_string(),
        version: SCHEMA_VERSION,
        rows: best,
    }
}

/// Ratios new/old of Mrays/s (from the median times), and of the fastest passes' speeds,
/// for rows present in both reports: the old row of the same preset and ray count where
/// there is one, else the first of the same scene, backend, workload and size (so that two
/// presets can be compared). The fastest pass is the one least disturbed by whatever else
/// the machine runs; where it and the median disagree, the machine was noisy.
pub fn format_comparison(old: &BenchReport, new: &BenchReport) -> String {
    let mut out = format!(
        "{:<28} {:<4} {:<8} {:>11} {:>11} {:>8} {:>11}\n",
        "scene", "back", "workload", "old Mrays/s", "new Mrays/s", "speedup", "min speedup"
    );
    // Rows of two presets compared say so at the end of the line.
    let presets = |o: &BenchRow, n: &BenchRow| {
        if o.bvh_preset == n.bvh_preset {
            String::new()
        } else {
            format!("  {} -> {}", o.bvh_preset, n.bvh_preset)
        }
    };
    for n in &new.rows {
        let matching = old.rows.iter().find(|o| same_measurement(o, n));
        let Some(o) = matching.or_else(|| old.rows.iter().find(|o| same_row(o, n))) else {
            continue;
        };
        let name = Path::new(&n.scene)
            .file_stem()
            .map_or(n.scene.clone(), |s| s.to_string_lossy().into_owned());
        out.push_str(&format!(
            "{:<28} {:<4} {:<8} {:>11.2} {:>11.2} {:>7.2}x {:>10.2}x{}\n",
            truncate(&name, 28),
            format!("{:?}", n.backend).to_lowercase(),
            n.workload.name(),
            o.mrays_per_second,
            n.mrays_per_second,
            n.mrays_per_second / o.mrays_per_second.max(1e-12),
            (n.rays as f64 / n.min_seconds.max(1e-12)) / (o.rays as f64 / o.min_seconds.max(1e-12)),
            presets(o, n),
        ));
    }
    out
}
