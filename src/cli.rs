//! The command line: clap definitions and one function per subcommand.

/// `println!` that ignores a closed stdout (`specula diff a b | head -1` must not panic).
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout().lock(), $($arg)*);
    }};
}

/// `print!` that ignores a closed stdout.
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stdout().lock(), $($arg)*);
    }};
}

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use specula::bench::{self, BenchBackend, BenchOptions, BenchReport, Workload};
use specula::bvh::BvhPreset;
use specula::gpu::{self, ContextOptions, DeviceSelector};
use specula::prepared::Crop;
use specula::scene::{self, Scene, ShadingMode};
use specula::tiles::{self, TileInfo};
use specula::{RenderOptions, RenderStats, image_io, prepare};

#[derive(Debug, Parser)]
#[command(
    name = "specula",
    version,
    about = "A ray tracer with the classic OpenGL lighting model"
)]
pub struct Args {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Render a scene (the built-in default when none is given) to a PNG.
    Render(RenderArgs),
    /// Print a scene's triangles, lights, materials, bounds and BVH statistics.
    Info {
        /// A .toml, .gltf or .glb scene, or `default` for the built-in one.
        scene: PathBuf,
        /// BVH build preset.
        #[arg(long, value_enum, default_value_t)]
        bvh: BvhPreset,
    },
    /// List the Vulkan devices and their limits.
    Devices,
    /// Measure ray throughput of both backends on standard workloads.
    Bench(BenchArgs),
    /// Compare two images: max difference, share of pixels over a threshold, RMSE, PSNR.
    /// Exit 0 when the share over the threshold is at most --allow, 1 when it is more,
    /// 2 when an image cannot be read or the sizes differ.
    Diff {
        a: PathBuf,
        b: PathBuf,
        /// Write a heat map of the differences as a PNG.
        #[arg(long)]
        heatmap: Option<PathBuf>,
        /// In levels of 255: pixels whose largest channel difference exceeds it count.
        #[arg(long, default_value_t = 2.0)]
        threshold: f64,
        /// The share of pixels (0 to 1) allowed over the threshold.
        #[arg(long, default_value_t = 0.0)]
        allow: f64,
    },
    /// Put the pieces of a frame rendered with --crop or --tile together into one PNG,
    /// checking that they belong to the same scene, size, settings and backend.
    Merge {
        /// PNGs written by `specula render --crop/--tile`.
        #[arg(required = true)]
        pieces: Vec<PathBuf>,
        #[arg(short, long)]
        output: PathBuf,
    },
    /// Print a built-in scene as TOML.
    Scene {
        #[arg(value_enum)]
        name: BuiltinScene,
    },
}

#[derive(Debug, clap::Args)]
struct BenchArgs {
    /// Scenes to measure (`default` is the built-in scene); the built-in scene and the
    /// sample models in tests/data when none are given.
    scenes: Vec<PathBuf>,
    /// Backends, comma-separated.
    #[arg(long, value_enum, value_delimiter = ',', default_values = ["cpu", "gpu"])]
    backend: Vec<BenchBackend>,
    /// Workloads, comma-separated (the README defines each).
    #[arg(long, value_enum, value_delimiter = ',', default_values = ["primary", "shadow", "random", "render"])]
    workload: Vec<Workload>,
    #[arg(long, default_value_t = 1920)]
    width: u32,
    #[arg(long, default_value_t = 1080)]
    height: u32,
    /// BVH build preset.
    #[arg(long, value_enum, default_value_t)]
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
    /// Also write the results as JSON (schema "specula-bench", version 1).
    #[arg(long)]
    json: Option<PathBuf>,
    /// Print the ratios between earlier --json files instead of measuring. Each side may
    /// be several files, comma-separated: each row then takes its best run, so that runs
    /// alternating between two builds can be compared on a machine whose speed drifts.
    #[arg(long, num_args = 2, value_names = ["OLD", "NEW"])]
    compare: Option<Vec<String>>,
    /// Write each scene's triangles, its primary, shadow and random rays and the CPU's
    /// hits under DIR/<scene> instead of measuring, for tracing them with another ray
    /// tracer (README, "Benchmarks"; `benches/embree.py` traces them with Embree).
    /// All three workloads are written, whatever --workload, --backend and --runs say.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["compare", "json"])]
    export_rays: Option<PathBuf>,
}

/// Outputs beside the image, from the pixel-centre camera ray's first hit.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Aov {
    /// Distance along the camera ray (0 where it hits nothing).
    Depth,
    /// Shading normal, facing the camera.
    Normal,
    /// Diffuse colour times texture.
    Albedo,
    /// Kind (1 triangle, 2 sphere, 3 plane) and index, as floats.
    Primitive,
    /// Share of the light reaching the point past the shadow rays.
    Shadow,
}

impl Aov {
    fn name(self) -> &'static str {
        match self {
            Aov::Depth => "depth",
            Aov::Normal => "normal",
            Aov::Albedo => "albedo",
            Aov::Primitive => "primitive",
            Aov::Shadow => "shadow",
        }
    }

    fn constant(self) -> u32 {
        use specula::layout::*;
        match self {
            Aov::Depth => AOV_DEPTH,
            Aov::Normal => AOV_NORMAL,
            Aov::Albedo => AOV_ALBEDO,
            Aov::Primitive => AOV_PRIMITIVE,
            Aov::Shadow => AOV_SHADOW,
        }
    }
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum BuiltinScene {
    /// The default scene `specula render` shows.
    Default,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Backend {
    /// A hardware GPU when one is present, otherwise the CPU backend (with a warning when
    /// there is no Vulkan device at all). A Vulkan device that runs on the processor
    /// (lavapipe) is only used when asked for with --backend gpu or --device.
    Auto,
    /// The Vulkan compute backend; fails when no device is present.
    Gpu,
    /// The CPU reference renderer.
    Cpu,
}

#[derive(Debug, clap::Args)]
struct RenderArgs {
    /// A .toml, .gltf or .glb scene; the built-in default scene when omitted or `default`.
    scene: Option<PathBuf>,
    /// Output image: .png (8 or 16 bits, clamped), .exr or .hdr (linear, unclamped).
    #[arg(short, long, default_value = "out.png")]
    output: PathBuf,
    /// Bits per channel of a PNG output: 8 or 16.
    #[arg(long, default_value_t = 8)]
    bit_depth: u8,
    /// Print a JSON summary of the render on stdout (the only thing printed there).
    #[arg(long)]
    json: bool,
    /// Render only pixels x0..x1, y0..y1 of the frame (x1, y1 exclusive) into the output.
    #[arg(long, value_parser = parse_crop, conflicts_with = "tile")]
    crop: Option<Crop>,
    /// Render tile I of N (0 <= I < N): the frame's rows split into N bands.
    #[arg(long, value_parser = parse_tile)]
    tile: Option<(u32, u32)>,
    /// Also write these outputs, each as `<stem>.<aov>.exr` beside the image.
    #[arg(long, value_enum, value_delimiter = ',')]
    aov: Vec<Aov>,
    /// Refuse a frame buffer and BVH needing more host memory than this (bytes, or with
    /// a K, M or G suffix).
    #[arg(long, value_parser = parse_size)]
    max_memory: Option<u64>,
    /// Image width in pixels (overrides the scene's).
    #[arg(long)]
    width: Option<u32>,
    /// Image height in pixels (overrides the scene's).
    #[arg(long)]
    height: Option<u32>,
    #[arg(long, value_enum, default_value = "auto")]
    backend: Backend,
    /// Vulkan device: an index from `specula devices` or part of its name.
    #[arg(long)]
    device: Option<DeviceSelector>,
    /// Shade every mesh this way, whatever the scene says.
    #[arg(long, value_enum)]
    shading: Option<ShadingMode>,
    /// Samples per pixel (jittered strata; 1 traces the pixel centre).
    #[arg(long)]
    spp: Option<u32>,
    /// Deepest reflection/refraction ray tree (default: the scene's, 5); 0 for local
    /// shading only.
    #[arg(long)]
    max_depth: Option<u32>,
    /// glTF camera index (into the file's `cameras`).
    #[arg(long)]
    camera: Option<usize>,
    /// Encode the PNG as sRGB (the default for glTF scenes).
    #[arg(long, conflicts_with = "linear")]
    srgb: bool,
    /// Write the linear values as they are (the default for TOML scenes).
    #[arg(long)]
    linear: bool,
    /// BVH build preset.
    #[arg(long, value_enum, default_value_t)]
    bvh: BvhPreset,
}

pub fn run(args: Args) -> Result<ExitCode> {
    match args.command {
        Command::Render(r) => render(r),
        Command::Info { scene, bvh } => info(&scene, bvh),
        Command::Devices => devices(),
        Command::Bench(b) => bench(b),
        Command::Diff {
            a,
            b,
            heatmap,
            threshold,
            allow,
        } => return Ok(diff(&a, &b, heatmap.as_deref(), threshold, allow)),
        Command::Merge { pieces, output } => merge(&pieces, &output),
        Command::Scene { name } => {
            match name {
                BuiltinScene::Default => out!("{}", scene::builtin::DEFAULT_SCENE_TOML),
            }
            Ok(())
        }
    }
    .map(|()| ExitCode::SUCCESS)
}

/// `specula diff`: its own exit codes, 2 for anything that stops the comparison.
fn diff(a: &Path, b: &Path, heatmap: Option<&Path>, threshold: f64, allow: f64) -> ExitCode {
    let fail = |message: String| {
        eprintln!("error: {message}");
        ExitCode::from(2)
    };
    if !(threshold >= 0.0 && (0.0..=1.0).contains(&allow)) {
        return fail(format!(
            "--threshold {threshold} must be at least 0 and --allow {allow} between 0 and 1"
        ));
    }
    let (wa, ha, pa) = match image_io::read_rgb_f32(a) {
        Ok(i) => i,
        Err(e) => return fail(e.to_string()),
    };
    let (wb, hb, pb) = match image_io::read_rgb_f32(b) {
        Ok(i) => i,
        Err(e) => return fail(e.to_string()),
    };
    if (wa, ha) != (wb, hb) {
        return fail(format!(
            "{} is {wa}x{ha} but {} is {wb}x{hb}",
            a.display(),
            b.display()
        ));
    }
    let report = specula::compare::diff_rgb(&pa, &pb, wa, ha, threshold);
    outln!("max difference: {:.3}/255", report.max_difference);
    outln!(
        "over {threshold}/255: {} pixels ({:.4}%)",
        report.pixels_over,
        100.0 * report.fraction_over
    );
    outln!("RMSE: {:.4}/255", report.rmse);
    outln!("PSNR: {:.2} dB", report.psnr_db);
    if let Some(path) = heatmap {
        let rgb = specula::compare::heatmap(&report, threshold);
        if let Err(e) = image_io::write_rgb8_png(path, wa, ha, &rgb) {
            return fail(e.to_string());
        }
    }
    if report.fraction_over <= allow {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}

/// Loads the scene at `path`: the built-in default scene when there is none or it is
/// `default`, as `specula bench` names it.
fn load_scene(path: Option<&Path>, camera: Option<usize>) -> Result<Scene> {
    let scene = match path.filter(|p| p.as_os_str() != "default") {
        None => {
            if camera.is_some() {
                bail!("--camera picks a glTF camera; the default scene has one camera");
            }
            scene::builtin::default_scene()?
        }
        Some(path) => {
            let is_gltf = matches!(
                path.extension()
                    .and_then(|e| e.to_str())
                    .map(str::to_ascii_lowercase)
                    .as_deref(),
                Some("gltf" | "glb")
            );
            match camera {
                Some(_) if !is_gltf => {
                    bail!(
                        "{}: --camera picks a glTF camera; this is not a glTF file",
                        path.display()
                    )
                }
                Some(_) => scene::gltf::load_with_camera(path, camera)?,
                None => Scene::load(path)?,
            }
        }
    };
    for warning in &scene.warnings {
        eprintln!("warning: {warning}");
    }
    Ok(scene)
}

fn render(args: RenderArgs) -> Result<()> {
    let format = image_io::OutputFormat::for_path(&args.output, args.bit_depth)?;
    let scene = load_scene(args.scene.as_deref(), args.camera)?;
    let mut options = RenderOptions {
        width: args.width,
        height: args.height,
        shading: args.shading,
        spp: args.spp,
        max_depth: args.max_depth,
        crop: args.crop,
        max_memory: args.max_memory,
        bvh_preset: args.bvh,
        // A device is chosen after the BVH is built, so that the driver's memory does not
        // add to the build's peak; only the GPU traces when one is asked for.
        gpu_only: match args.backend {
            Backend::Cpu => false,
            Backend::Gpu => true,
            Backend::Auto => args.device.is_some(),
        },
        cpu_only: matches!(args.backend, Backend::Cpu),
    };
    if let Some((index, count)) = args.tile {
        let width = args.width.unwrap_or(scene.width);
        let height = args.height.unwrap_or(scene.height);
        options.crop = Some(Crop::tile(index, count, width, height)?);
    }
    let mut prepared = prepare(&scene, &options)?;
    let srgb = if args.srgb {
        true
    } else if args.linear {
        false
    } else {
        scene.render.srgb
    };
    // The prepared arrays are all the render reads: the loaded meshes go before the
    // upload, which holds the scene twice on a device in host memory.
    drop(scene);

    let context_options = ContextOptions {
        device: args.device.clone(),
        validation: false,
        ..ContextOptions::default()
    };
    let gpu = match args.backend {
        Backend::Cpu => None,
        // A device named on the command line is used whatever its kind.
        Backend::Gpu => Some(gpu::Renderer::new(&context_options)?),
        Backend::Auto if args.device.is_some() => Some(gpu::Renderer::new(&context_options)?),
        Backend::Auto => gpu::Renderer::for_auto(&context_options).unwrap_or_else(|e| {
            eprintln!("warning: rendering on the CPU: {e}");
            None
        }),
    };
    if gpu.is_some() {
        // `auto` chose a device: the CPU's tree is not needed during the upload.
        prepared.bvh8 = None;
    }
    let gpu_rendered = gpu.is_some();
    let backend_kind = if gpu_rendered { "gpu" } else { "cpu" };
    let mut outputs = vec![args.output.display().to_string()];
    let aov_path = |aov: Aov| {
        let stem = args
            .output
            .file_stem()
            .map_or("out".into(), |s| s.to_string_lossy());
        args.output
            .with_file_name(format!("{stem}.{}.exr", aov.name()))
    };
    let (image, stats, backend) = match gpu {
        Some(mut renderer) => {
            // The image and every AOV from one upload of the scene.
            let outputs_wanted: Vec<u32> = std::iter::once(specula::layout::AOV_COLOR)
                .chain(args.aov.iter().map(|aov| aov.constant()))
                .collect();
            let mut rendered = renderer
                .render_aovs(&prepared, &outputs_wanted)?
                .into_iter();
            let (image, stats) = rendered.next().expect("the image is rendered first");
            for (&aov, (values, _)) in args.aov.iter().zip(rendered) {
                let path = aov_path(aov);
                image_io::write_image(&path, &values, false, image_io::OutputFormat::Exr)?;
                outputs.push(path.display().to_string());
            }
            let name = format!("gpu ({})", renderer.context().info.name);
            (image, stats, name)
        }
        None => {
            let bar = progress_bar(prepared.height() as u64);
            let progress = |done: u64| bar.set_position(done);
            let (image, stats) = specula::cpu::render(&prepared, &progress);
            bar.finish_and_clear();
            for &aov in &args.aov {
                let values = specula::cpu::render_aov(&prepared, aov.constant());
                let path = aov_path(aov);
                image_io::write_image(&path, &values, false, image_io::OutputFormat::Exr)?;
                outputs.push(path.display().to_string());
            }
            let threads = rayon::current_num_threads();
            let simd = specula::cpu::simd::name(specula::cpu::simd::level());
            (image, stats, format!("cpu ({threads} threads, {simd})"))
        }
    };
    match format {
        image_io::OutputFormat::Png8 | image_io::OutputFormat::Png16 => {
            let info = TileInfo {
                scene_hash: tiles::scene_hash(&prepared),
                frame_width: prepared.width(),
                frame_height: prepared.height(),
                crop: prepared.crop,
                srgb,
                bit_depth: args.bit_depth,
                backend: backend_kind.to_string(),
            };
            tiles::write_png(&args.output, &image, &info)?;
        }
        _ => image_io::write_image(&args.output, &image, srgb, format)?,
    }
    print_summary(&args.output, &prepared, &backend, &stats);
    if args.json {
        let summary = serde_json::json!({
            "width": prepared.width(),
            "height": prepared.height(),
            "spp": prepared.frame.spp,
            "backend": backend,
            "seconds": stats.seconds,
            "gpu_seconds": stats.gpu_seconds,
            "camera_rays": stats.primary_rays,
            "mrays_per_second": stats.primary_rays as f64 / stats.seconds.max(1e-9) / 1e6,
            "bvh_preset": prepared.bvh_preset.name(),
            "bvh_build_seconds": prepared.tree_build_time(gpu_rendered).as_secs_f64(),
            "outputs": outputs,
        });
        outln!("{summary}");
    }
    Ok(())
}

fn parse_crop(text: &str) -> Result<Crop, String> {
    let numbers: Vec<u32> = text
        .split(',')
        .map(|n| n.trim().parse::<u32>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("{text}: expected x0,y0,x1,y1 in pixels"))?;
    match numbers[..] {
        [x0, y0, x1, y1] => Ok(Crop { x0, y0, x1, y1 }),
        _ => Err(format!("{text}: expected x0,y0,x1,y1 in pixels")),
    }
}

fn parse_size(text: &str) -> Result<u64, String> {
    let t = text.trim();
    let (digits, unit) = match t.char_indices().last() {
        Some((i, c)) if c.is_ascii_alphabetic() => (&t[..i], c.to_ascii_uppercase()),
        _ => (t, 'B'),
    };
    let shift = match unit {
        'B' => 0,
        'K' => 10,
        'M' => 20,
        'G' => 30,
        _ => {
            return Err(format!(
                "{text}: expected bytes, or a number with K, M or G"
            ));
        }
    };
    digits
        .trim()
        .parse::<u64>()
        .ok()
        .and_then(|n| n.checked_mul(1 << shift))
        .ok_or_else(|| format!("{text}: expected bytes, or a number with K, M or G"))
}

fn parse_tile(text: &str) -> Result<(u32, u32), String> {
    let (i, n) = text
        .split_once('/')
        .ok_or_else(|| format!("{text}: expected I/N"))?;
    let parse = |s: &str| {
        s.trim()
            .parse::<u32>()
            .map_err(|_| format!("{text}: expected I/N"))
    };
    Ok((parse(i)?, parse(n)?))
}

fn merge(paths: &[PathBuf], output: &Path) -> Result<()> {
    let pieces = paths
        .iter()
        .map(|p| Ok((p.as_path(), tiles::read_piece(p)?)))
        .collect::<Result<Vec<_>>>()?;
    tiles::merge(&pieces, output)?;
    eprintln!("{}: merged {} pieces", output.display(), pieces.len());
    Ok(())
}

fn devices() -> Result<()> {
    let devices = gpu::list_devices()?;
    if devices.is_empty() {
        bail!("no Vulkan device with a compute queue (install mesa-vulkan-drivers for lavapipe)");
    }
    for d in devices {
        outln!(
            "{}: {} ({}, Vulkan {}, driver {})",
            d.index,
            d.name,
            d.device_type,
            d.api_version,
            d.driver
        );
        outln!(
            "   maxStorageBufferRange {} MiB, maxTexelBufferElements {}, maxComputeWorkGroupCount {:?}, maxComputeWorkGroupInvocations {}, maxPushConstantsSize {}, subgroup size {}, timestamp period {} ns, device-local memory {} MiB, scene arrays in {} texel buffers",
            d.max_storage_buffer_range >> 20,
            d.max_texel_buffer_elements,
            d.max_compute_work_group_count,
            d.max_compute_work_group_invocations,
            d.max_push_constants_size,
            d.subgroup_size,
            d.timestamp_period_ns,
            d.device_local_bytes >> 20,
            d.texel_buffers().name()
        );
    }
    Ok(())
}

fn progress_bar(rows: u64) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(Some(rows), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} rendering {bar:40} {percent:>3}% {elapsed} (eta {eta})",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    // Only renders that take longer than a moment show the bar.
    bar.set_draw_target(ProgressDrawTarget::hidden());
    let visible = bar.clone();
    std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(750));
        if !visible.is_finished() {
            visible.set_draw_target(ProgressDrawTarget::stderr());
        }
    });
    bar
}

fn print_summary(
    output: &Path,
    prepared: &specula::PreparedScene,
    backend: &str,
    stats: &RenderStats,
) {
    let mrays = stats.primary_rays as f64 / stats.seconds.max(1e-9) / 1e6;
    let gpu = stats
        .gpu_seconds
        .map(|s| format!(" (GPU {s:.3} s)"))
        .unwrap_or_default();
    eprintln!(
        "{}: {}x{}, {} spp, {backend}, {:.3} s{gpu}, {mrays:.2} Mrays/s (camera rays)",
        output.display(),
        prepared.width(),
        prepared.height(),
        prepared.frame.spp,
        stats.seconds,
    );
}

fn info(path: &Path, preset: BvhPreset) -> Result<()> {
    let scene = load_scene(Some(path), None)?;
    let start = Instant::now();
    let prepared = prepare(
        &scene,
        &RenderOptions {
            bvh_preset: preset,
            ..RenderOptions::default()
        },
    )
    .with_context(|| format!("{}: preparing the scene", path.display()))?;
    let prepare_time = start.elapsed();
    let bounds = scene.bounds();
    outln!("scene:      {}", path.display());
    outln!("image:      {}x{}", scene.width, scene.height);
    outln!(
        "geometry:   {} triangles in {} meshes, {} vertices, {} spheres, {} planes",
        scene.triangle_count(),
        scene.meshes.len(),
        prepared.vertices.len(),
        scene.spheres.len(),
        scene.planes.len()
    );
    outln!("lights:     {}", scene.lights.len());
    outln!("materials:  {}", scene.materials.len());
    if bounds.is_empty() {
        outln!("bounds:     empty");
    } else {
        outln!(
            "bounds:     [{:.4}, {:.4}, {:.4}] to [{:.4}, {:.4}, {:.4}]",
            bounds.min.x,
            bounds.min.y,
            bounds.min.z,
            bounds.max.x,
            bounds.max.y,
            bounds.max.z
        );
    }
    outln!(
        "bvh:        {} nodes, depth {}; GPU {} eight-wide nodes, depth {}; preset {}, built in {:.3} s for the CPU, {:.3} s for the GPU (prepare {:.3} s)",
        prepared.nodes.len(),
        prepared.bvh_depth,
        prepared.wide_nodes.len(),
        prepared.wide_depth,
        prepared.bvh_preset.name(),
        prepared.bvh_build_time.as_secs_f64(),
        prepared.wide_build_time.as_secs_f64(),
        prepare_time.as_secs_f64()
    );
    let bvh_bytes = size_of_val(prepared.wide_nodes.as_slice()) as u64;
    let triangle_bytes =
        (prepared.wide_slots.len() * size_of::<specula::layout::GpuTriangle>()) as u64;
    let buffer_bytes = gpu::Renderer::scene_buffer_bytes(&prepared);
    let per_triangle = |bytes: u64| bytes as f64 / prepared.triangles.len().max(1) as f64;
    outln!(
        "device:     BVH {} + triangles {} ({:.0} B a triangle); all scene buffers {} ({:.0} B a triangle)",
        gpu::render::human_bytes(bvh_bytes),
        gpu::render::human_bytes(triangle_bytes),
        per_triangle(bvh_bytes + triangle_bytes),
        gpu::render::human_bytes(buffer_bytes),
        per_triangle(buffer_bytes)
    );
    Ok(())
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

fn bench(args: BenchArgs) -> Result<()> {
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
    let scenes = if args.scenes.is_empty() {
        let mut scenes = bench::default_scenes();
        // The built-in scene has spheres and a plane, which the export cannot carry.
        scenes.retain(|p| !exporting || p.as_os_str() != "default");
        scenes
    } else {
        args.scenes.clone()
    };
    if exporting {
        let mut stems: Vec<_> = scenes.iter().map(|p| export_folder(p)).collect();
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
    let mut gpu = None;
    if args.backend.contains(&BenchBackend::Gpu) && !exporting {
        match gpu::Renderer::new(&ContextOptions::default()) {
            Ok(r) => gpu = Some(r),
            Err(e) => eprintln!("warning: skipping the GPU rows: {e}"),
        }
    }
    let mut rows = Vec::new();
    for path in &scenes {
        let scene = load_scene(Some(path), None)?;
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
        let name = path.display().to_string();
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
                let renderer = match backend {
                    BenchBackend::Cpu => None,
                    BenchBackend::Gpu => match gpu.as_mut() {
                        Some(r) => Some(r),
                        None => continue,
                    },
                };
                eprintln!("bench: {name} {backend:?} {workload:?}");
                let row = bench::run_row(&prepared_rays, workload, renderer, &options)?;
                rows.push(row);
            }
        }
    }
    if exporting {
        return Ok(());
    }
    out!("{}", bench::format_table(&rows));
    if let Some(path) = &args.json {
        let report = BenchReport {
            schema: bench::SCHEMA.to_string(),
            version: bench::SCHEMA_VERSION,
            rows,
        };
        let text = serde_json::to_string_pretty(&report)?;
        image_io::write_atomically(path, text.as_bytes())?;
    }
    Ok(())
}
