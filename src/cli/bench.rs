//! `specula bench`: the workloads measured on the backends, compared, or exported.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

use specula::BvhPreset;
use specula::bench::{self, BenchBackend, BenchOptions, BenchReport, Workload};
use specula::gpu::ContextOptions;
use specula::{Backend, Engine, RenderOptions, prepare};

use super::{choice, load_scene};

#[derive(Debug, clap::Args)]
pub(crate) struct BenchArgs {
    /// Scenes to measure (`default` is the built-in scene); the built-in scene and the
    /// sample models of tests/data, which the binary carries, when none are given.
    scenes: Vec<PathBuf>,
    /// Backends, comma-separated.
    #[arg(long, value_parser = choice::<BenchBackend>(), value_delimiter = ',', default_values = ["cpu", "gpu"])]
    backend: Vec<BenchBackend>,
    /// Workloads, comma-separated (docs/performance.md defines each).
    #[arg(long, value_parser = choice::<Workload>(), value_delimiter = ',', default_values = ["primary", "shadow", "random", "render"])]
    workload: Vec<Workload>,
    #[arg(long, default_value_t = 1920)]
    width: u32,
    #[arg(long, default_value_t = 1080)]
    height: u32,
    /// BVH build preset.
    #[arg(long, value_parser = choice::<BvhPreset>(), default_value = "auto")]
    bvh: BvhPreset,
    /// Measured runs per row, after the warm-up.
    #[arg(long, default_value_t = 5)]
    runs: u32,
    /// Unmeasured runs first.
    #[arg(long, default_value_t = 1)]
    warmup: u32,
    /// Rays of the random workload.
    #[arg(long, default_value_t = 1 << 20)]
    rays: u32,
    /// Print the results as JSON on stdout (schema "specula-bench", version 1), the table
    /// on stderr: `specula bench --json > run.json`.
    #[arg(long)]
    json: bool,
    /// Print the ratios between earlier --json files instead of measuring. Each side may
    /// be several files, comma-separated: each row then takes its best run, so that runs
    /// alternating between two builds can be compared on a machine whose speed drifts.
    #[arg(long, num_args = 2, value_names = ["OLD", "NEW"])]
    compare: Option<Vec<String>>,
    /// Write each scene's triangles, its primary, shadow and random rays and the CPU's
    /// hits under DIR/<scene> instead of measuring, for tracing them with another ray
    /// tracer (docs/performance.md, "Benchmarks"; `benches/embree.py` traces them with Embree).
    /// All three workloads are written, whatever --workload, --backend and --runs say.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["compare", "json"])]
    export_rays: Option<PathBuf>,
    /// Let the scenes read files from DIR too. Repeatable.
    #[arg(long, value_name = "DIR")]
    allow_path: Vec<PathBuf>,
}

fn read_report(path: &Path) -> Result<BenchReport> {
    let text = std::fs::read_to_string(path).with_context(|| format!("{}", path.display()))?;
    let report: BenchReport = serde_json::from_str(&text)
        .with_context(|| format!("{}: not a specula bench JSON file", path.display()))?;
    if report.schema != bench::SCHEMA || report.version != bench::SCHEMA_VERSION {
        bail!(
            "{}: schema {} version {}, expected {} version {}",
            path.display(),
            report.schema,
            report.version,
            bench::SCHEMA,
            bench::SCHEMA_VERSION
        );
    }
    Ok(report)
}

/// The folder `--export-rays` writes a scene's files to, under its directory: the file's
/// stem, or `default` for the built-in scene.
fn export_folder(path: &Path) -> std::ffi::OsString {
    path.file_stem().unwrap_or(path.as_os_str()).to_os_string()
}

pub(super) fn bench(args: BenchArgs) -> Result<()> {
    if let Some(files) = &args.compare {
        let side = |list: &str| -> Result<BenchReport> {
            let reports = list
                .split(',')
                .map(str::trim)
                .filter(|path| !path.is_empty())
                .map(|path| read_report(Path::new(path)))
                .collect::<Result<Vec<_>>>()?;
            Ok(bench::best_of(reports))
        };
        let (old, new) = (side(&files[0])?, side(&files[1])?);
        out!("{}", bench::format_comparison(&old, &new));
        return Ok(());
    }
    if args.runs == 0 {
        bail!("--runs must be at least 1");
    }
    let exporting = args.export_rays.is_some();
    // Kept until the end: the embedded scenes' files live in its folder.
    let standard = args
        .scenes
        .is_empty()
        .then(bench::standard_scenes)
        .transpose()?;
    let scenes: Vec<(String, PathBuf)> = match &standard {
        Some(standard) => {
            let mut scenes = standard.scenes.clone();
            // The built-in scene has spheres and a plane, which the export cannot carry.
            scenes.retain(|(name, _)| !exporting || name != "default");
            scenes
        }
        None => args
            .scenes
            .iter()
            .map(|p| (p.display().to_string(), p.clone()))
            .collect(),
    };
    if exporting {
        let mut stems: Vec<_> = scenes.iter().map(|(_, p)| export_folder(p)).collect();
        stems.sort();
        if let Some(pair) = stems.windows(2).find(|w| w[0] == w[1]) {
            bail!(
                "--export-rays: two scenes would both be written to the folder {}",
                pair[0].to_string_lossy()
            );
        }
    }
    let options = BenchOptions {
        runs: args.runs,
        warmup: args.warmup,
        random_rays: args.rays,
    };
    let mut cpu = Engine::new(Backend::Cpu, &ContextOptions::default())?;
    let mut gpu = None;
    if args.backend.contains(&BenchBackend::Gpu) && !exporting {
        match Engine::new(Backend::Gpu, &ContextOptions::default()) {
            Ok(engine) => gpu = Some(engine),
            Err(e) => eprintln!("warning: skipping the GPU rows: {e}"),
        }
    }
    let mut rows = Vec::new();
    for (name, path) in &scenes {
        let mut scene = load_scene(Some(path), None, &args.allow_path, None)?;
        super::print_warnings(&scene);
        specula::bench::use_bench_lights(&mut scene);
        let prepared = prepare(
            &scene,
            &RenderOptions {
                width: Some(args.width),
                height: Some(args.height),
                bvh_preset: args.bvh,
                // Without a GPU row, neither the GPU's tree's build nor its memory.
                cpu_only: gpu.is_none(),
                ..RenderOptions::default()
            },
        )?;
        let bounds = scene.bounds();
        let bounds = if bounds.is_empty() {
            (glam::Vec3::splat(-1.0), glam::Vec3::splat(1.0))
        } else {
            (bounds.min, bounds.max)
        };
        let name = name.clone();
        let prepared_rays =
            bench::BenchScene::new(name.clone(), &prepared, bounds, options.random_rays);
        if let Some(dir) = &args.export_rays {
            let dir = dir.join(export_folder(path));
            bench::export_rays(&prepared_rays, &dir)?;
            eprintln!("bench: wrote {name}'s rays to {}", dir.display());
            continue;
        }
        for &backend in &args.backend {
            for &workload in &args.workload {
                let engine = match backend {
                    BenchBackend::Cpu => &mut cpu,
                    BenchBackend::Gpu => match gpu.as_mut() {
                        Some(engine) => engine,
                        None => continue,
                    },
                };
                eprintln!("bench: {name} {} {}", backend.name(), workload.name());
                let row = bench::run_row(&prepared_rays, workload, engine, &options)?;
                rows.push(row);
            }
        }
    }
    if exporting {
        return Ok(());
    }
    if args.json {
        eprint!("{}", bench::format_table(&rows));
        let report = BenchReport {
            schema: bench::SCHEMA.to_string(),
            version: bench::SCHEMA_VERSION,
            rows,
        };
        outln!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        out!("{}", bench::format_table(&rows));
    }
    Ok(())
}
