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

mod rays;
mod report;
mod scenes;

#[cfg(test)]
mod tests;

use serde::{Deserialize, Serialize};

use crate::abi::{GpuRayHit, HitKind};
use crate::engine::Engine;
use crate::error::Error;

pub use rays::{
    BenchScene, PRIMARY_BLOCK, RAYS_SCHEMA, export_rays, primary_pixels, primary_rays, random_rays,
    shadow_rays,
};
pub use report::{best_of, format_comparison, format_table};
pub use scenes::{StandardScenes, standard_scenes};

/// The JSON file's `schema` field.
pub const SCHEMA: &str = "specula-bench";
/// The JSON file's `version` field; bumped when a field changes meaning.
pub const SCHEMA_VERSION: u32 = 1;

/// A benchmark workload (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Workload {
    Primary,
    Shadow,
    Random,
    Render,
}

impl Workload {
    pub const ALL: [Workload; 4] = [
        Workload::Primary,
        Workload::Shadow,
        Workload::Random,
        Workload::Render,
    ];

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
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BenchBackend {
    Cpu,
    Gpu,
}

impl BenchBackend {
    pub const ALL: [BenchBackend; 2] = [BenchBackend::Cpu, BenchBackend::Gpu];

    /// The name the command line, the JSON and the table use.
    pub fn name(self) -> &'static str {
        match self {
            BenchBackend::Cpu => "cpu",
            BenchBackend::Gpu => "gpu",
        }
    }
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

/// Lights a scene for the benchmarks. A scene without lights of its own gets a headlight
/// at the eye from its loader, and no shadow ray from a surface the camera sees toward it
/// is blocked: its shadow workload would trace only misses. Such a scene is lit instead
/// as the headlight of earlier releases lit it, by a white directional light from the
/// camera's side (toward `eye − target`), so that the shadow rays measured stay the same
/// from release to release.
pub fn use_bench_lights(scene: &mut crate::Scene) {
    let headlight = crate::scene::gltf::headlight(&scene.camera);
    if scene.lights.len() == 1 && scene.lights[0] == headlight {
        scene.lights[0] = crate::scene::Light {
            kind: crate::scene::LightKind::Directional {
                direction: (scene.camera.eye - scene.camera.target).normalize(),
            },
            ..crate::scene::Light::default()
        };
    }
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

/// Runs one workload on `engine`'s backend.
pub fn run_row(
    bench: &BenchScene,
    workload: Workload,
    engine: &mut Engine,
    options: &BenchOptions,
) -> Result<BenchRow, Error> {
    let scene = bench.scene;
    reset_peak_rss();
    let (rays, query) = bench.rays(workload);
    let ray_count = if workload == Workload::Render {
        scene.width() as u64 * scene.height() as u64 * scene.frame.spp as u64
    } else {
        rays.len() as u64
    };
    let mut times = Vec::new();
    let mut walls = Vec::new();
    let mut hit_count = 0u64;
    let (backend, device, driver, device_bytes) = match &*engine {
        Engine::Gpu(r) => (
            BenchBackend::Gpu,
            r.context().info.name.clone(),
            r.context().info.driver.clone(),
            Some(crate::gpu::Renderer::device_bytes(scene) + rays.len() as u64 * 48),
        ),
        Engine::Cpu { .. } => (
            BenchBackend::Cpu,
            cpu_description(),
            "rayon".to_string(),
            None,
        ),
    };
    let gpu = engine.is_gpu();
    // One buffer for every run's hits, as a caller tracing batch after batch would keep:
    // the runs then do not measure the kernel zeroing a fresh allocation's pages.
    let mut hits = vec![GpuRayHit::default(); rays.len()];
    for run in 0..options.warmup + options.runs {
        let (seconds, wall, hits_found) = if workload == Workload::Render {
            let (_, stats) = engine.render(scene, &|_| {})?;
            let seconds = stats.gpu_seconds.unwrap_or(stats.seconds);
            (seconds, gpu.then_some(stats.seconds), None)
        } else {
            let stats = engine.trace_into(scene, rays, query, &mut hits)?;
            let count = hits
                .iter()
                .filter(|h| h.kind != HitKind::None.code())
                .count() as u64;
            let seconds = stats.gpu_seconds.unwrap_or(stats.wall_seconds);
            (seconds, gpu.then_some(stats.wall_seconds), Some(count))
        };
        if run >= options.warmup {
            times.push(seconds);
            walls.extend(wall);
        }
        if let Some(count) = hits_found {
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
        bvh_build_seconds: scene.tree_build_time(gpu).as_secs_f64(),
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
