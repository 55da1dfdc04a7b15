//! `specula render`: a scene to an image (and the outputs beside it), on the backend
//! asked for.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Result, bail};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use specula::Aov;
use specula::BvhPreset;
use specula::gpu::{ContextOptions, DeviceSelector};
use specula::scene::ShadingMode;
use specula::tiles::{self, TileInfo};
use specula::{Backend, Crop, Engine, RenderOptions, RenderStats, image_io};

use super::{Choice, about_scene, choice, load_scene};

#[derive(Debug, clap::Args)]
pub(crate) struct RenderArgs {
    /// A .toml, .gltf or .glb scene; the built-in default scene when omitted or `default`.
    scene: Option<PathBuf>,
    /// Output image: .png (8 or 16 bits, clamped), .exr or .hdr (linear, unclamped).
    #[arg(short, long, default_value = "out.png")]
    output: PathBuf,
    /// Bits per channel of a PNG output: 8 (the default) or 16.
    #[arg(long)]
    bit_depth: Option<u8>,
    /// Print a JSON summary of the render on stdout (the only thing printed there).
    #[arg(long)]
    json: bool,
    /// Render only pixels x0..x1, y0..y1 of the frame (x1, y1 exclusive) into the output.
    #[arg(long, value_parser = parse_crop, conflicts_with = "tile")]
    crop: Option<Crop>,
    /// Render tile I of N (0 <= I < N): the frame's rows split into N bands.
    #[arg(long, value_parser = parse_tile)]
    tile: Option<(u32, u32)>,
    /// Also write these outputs, each as `<stem>.<aov>.exr` (or `.png`) beside the image.
    #[arg(long, value_parser = choice::<Aov>(), value_delimiter = ',')]
    aov: Vec<Aov>,
    /// How --aov outputs are written: `exr`, the values themselves, or `png`, previews
    /// any viewer shows (depth from white to dark grey, normals as 0.5·n + 0.5, one
    /// colour per primitive).
    #[arg(long, value_enum, default_value = "exr")]
    aov_format: AovFormat,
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
    /// Which renderer.
    #[arg(long, value_parser = choice::<Backend>(), default_value = "auto")]
    backend: Backend,
    /// Vulkan device: an index from `specula devices` or part of its name.
    #[arg(long)]
    device: Option<DeviceSelector>,
    /// Shade every mesh this way, whatever the scene says. Several, comma-separated,
    /// render a labelled montage of them side by side.
    #[arg(long, value_parser = choice::<ShadingMode>(), value_delimiter = ',')]
    shading: Vec<ShadingMode>,
    /// Samples per pixel (jittered strata; 1 traces the pixel centre). Several,
    /// comma-separated, render a montage.
    #[arg(long, value_delimiter = ',')]
    spp: Vec<u32>,
    /// Deepest reflection/refraction ray tree (default: the scene's, 5); 0 for local
    /// shading only. Several, comma-separated, render a montage.
    #[arg(long, value_delimiter = ',')]
    max_depth: Vec<u32>,
    /// glTF camera index (into the file's `cameras`).
    #[arg(long)]
    camera: Option<usize>,
    /// An equirectangular image around the scene (Radiance HDR, OpenEXR, PNG or JPEG),
    /// seen by the rays that hit nothing; it replaces the scene's background.
    #[arg(long, value_name = "FILE")]
    environment: Option<PathBuf>,
    /// Turns the --environment image about +Y, in degrees.
    #[arg(
        long,
        value_name = "DEGREES",
        requires = "environment",
        allow_negative_numbers = true
    )]
    environment_rotation: Option<f32>,
    /// Multiplies the --environment image's values.
    #[arg(long, value_name = "FACTOR", requires = "environment")]
    environment_intensity: Option<f32>,
    /// Let the scene read files from DIR too (textures, meshes, buffers, images); by
    /// default it reads only from its own folder. Repeatable.
    #[arg(long, value_name = "DIR")]
    allow_path: Vec<PathBuf>,
    /// Encode the PNG as sRGB (the default for glTF scenes).
    #[arg(long, conflicts_with = "linear")]
    srgb: bool,
    /// Write the linear values as they are (the default for TOML scenes).
    #[arg(long)]
    linear: bool,
    /// BVH build preset.
    #[arg(long, value_parser = choice::<BvhPreset>(), default_value = "auto")]
    bvh: BvhPreset,
}

/// The file format of the outputs beside the image.
#[derive(Clone, Copy, Debug, PartialEq, clap::ValueEnum)]
enum AovFormat {
    /// The values, 32-bit float.
    Exr,
    /// A preview of the values, mapped to visible colours.
    Png,
}

/// The outputs beside the image, by the names `--aov` takes and their files carry.
impl Choice for Aov {
    const ALL: &'static [Aov] = &[
        Aov::Depth,
        Aov::Normal,
        Aov::Albedo,
        Aov::Primitive,
        Aov::Shadow,
    ];

    fn name(self) -> &'static str {
        match self {
            Aov::Color => "color",
            Aov::Depth => "depth",
            Aov::Normal => "normal",
            Aov::Albedo => "albedo",
            Aov::Primitive => "primitive",
            Aov::Shadow => "shadow",
        }
    }

    fn help(self) -> &'static str {
        match self {
            Aov::Color => "the image",
            Aov::Depth => "distance along the camera ray (0 where it hits nothing)",
            Aov::Normal => "shading normal, facing the camera",
            Aov::Albedo => "diffuse colour times texture",
            Aov::Primitive => "kind (1 triangle, 2 sphere, 3 plane) and index, as floats",
            Aov::Shadow => "share of the light reaching the point past the shadow rays",
        }
    }
}

pub(super) fn render(args: RenderArgs) -> Result<()> {
    let start = Instant::now();
    let format = image_io::OutputFormat::for_path(&args.output, args.bit_depth)?;
    refuse_what_cannot_apply(&args, format)?;
    let mut scene = load_scene(
        args.scene.as_deref(),
        args.camera,
        &args.allow_path,
        args.max_memory,
    )?;
    if let Some(file) = &args.environment {
        scene.set_environment(
            file,
            args.environment_rotation.unwrap_or(0.0),
            args.environment_intensity.unwrap_or(1.0),
        )?;
    }
    let variants = variants(&args)?;
    let mut options = RenderOptions {
        width: args.width,
        height: args.height,
        shading: args.shading.first().copied(),
        spp: args.spp.first().copied(),
        max_depth: args.max_depth.first().copied(),
        crop: args.crop,
        max_memory: args.max_memory,
        bvh_preset: args.bvh,
        ..RenderOptions::default()
    };
    if let Some((index, count)) = args.tile {
        let width = args.width.unwrap_or(scene.width);
        let height = args.height.unwrap_or(scene.height);
        options.crop = Some(Crop::tile(index, count, width, height)?);
    }
    let device = ContextOptions {
        device: args.device.clone(),
        ..ContextOptions::default()
    };
    // Opening the device (probing Vulkan, for --backend auto) counts as loading.
    let mut engine = Engine::new(args.backend, &device)?;
    if let Some(reason) = engine.fallback() {
        eprintln!("warning: rendering on the CPU: {reason}");
    }
    let loaded = Instant::now();
    let srgb = if args.srgb {
        true
    } else if args.linear {
        false
    } else {
        scene.render.srgb
    };
    if variants.len() > 1 {
        super::print_warnings(&scene);
        return render_montage(
            &args,
            &scene,
            &options,
            &variants,
            &mut engine,
            srgb,
            format,
        );
    }
    let prepared = engine
        .prepare(&scene, &options)
        .map_err(about_scene(args.scene.as_deref()))?;
    super::print_warnings(&scene);
    let built = Instant::now();
    // The prepared arrays are all the render reads: the loaded meshes go before the
    // upload, which holds the scene twice on a device in host memory.
    drop(scene);

    // The image and every output beside it, from one upload of the scene on a GPU.
    let outputs: Vec<Aov> = std::iter::once(Aov::Color)
        .chain(args.aov.iter().copied())
        .collect();
    // The CPU backend tells its progress, row by row.
    let bar = (!engine.is_gpu()).then(|| progress_bar(prepared.height() as u64));
    let progress = |done| {
        if let Some(bar) = &bar {
            bar.set_position(done);
        }
    };
    let mut rendered = engine
        .render_outputs(&prepared, &outputs, &progress)
        .map_err(about_scene(args.scene.as_deref()))?
        .into_iter();
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    let (image, stats) = rendered.next().expect("the image is rendered first");
    let rendered_at = Instant::now();
    let mut written = vec![args.output.display().to_string()];
    for (&aov, (values, _)) in args.aov.iter().zip(rendered) {
        let stem = args
            .output
            .file_stem()
            .map_or("out".into(), |s| s.to_string_lossy());
        let extension = match args.aov_format {
            AovFormat::Exr => "exr",
            AovFormat::Png => "png",
        };
        let path = args
            .output
            .with_file_name(format!("{stem}.{}.{extension}", aov.name()));
        match args.aov_format {
            AovFormat::Exr => {
                image_io::write_image(&path, &values, false, image_io::OutputFormat::Exr)?
            }
            // Albedo is a colour, encoded as the image is; the rest are maps.
            AovFormat::Png => image_io::write_png(
                &path,
                &super::previews::preview(aov, &values),
                srgb && aov == Aov::Albedo,
            )?,
        }
        written.push(path.display().to_string());
    }
    match format {
        image_io::OutputFormat::Png8 | image_io::OutputFormat::Png16 => {
            let info = TileInfo {
                scene_hash: tiles::scene_hash(&prepared),
                frame_width: prepared.width(),
                frame_height: prepared.height(),
                crop: prepared.crop(),
                srgb,
                bit_depth: args.bit_depth.unwrap_or(8),
                backend: if engine.is_gpu() { "gpu" } else { "cpu" }.to_string(),
            };
            tiles::write_png(&args.output, &image, &info)?;
        }
        _ => image_io::write_image(&args.output, &image, srgb, format)?,
    }
    let done = Instant::now();
    let times = Times {
        load: loaded - start,
        build: built - loaded,
        render: rendered_at - built,
        write: done - rendered_at,
        total: done - start,
    };
    let backend = engine.description();
    print_summary(&args.output, &prepared, &backend, &stats, &times);
    if args.json {
        let c = prepared.crop();
        let summary = serde_json::json!({
            "width": prepared.width(),
            "height": prepared.height(),
            "crop": [c.x0, c.y0, c.x1, c.y1],
            "spp": prepared.spp(),
            "backend": backend,
            "seconds": stats.seconds,
            "load_seconds": times.load.as_secs_f64(),
            "build_seconds": times.build.as_secs_f64(),
            "render_seconds": times.render.as_secs_f64(),
            "write_seconds": times.write.as_secs_f64(),
            "total_seconds": times.total.as_secs_f64(),
            "gpu_seconds": stats.gpu_seconds,
            "camera_rays": stats.primary_rays,
            "mrays_per_second": stats.primary_rays as f64 / stats.seconds.max(1e-9) / 1e6,
            "bvh_preset": prepared.trees().preset.name(),
            "bvh_build_seconds": prepared.tree_build_time(engine.is_gpu()).as_secs_f64(),
            "outputs": written,
        });
        outln!("{summary}");
    }
    Ok(())
}

/// One render of a montage: its label and the options that differ.
struct Variant {
    label: String,
    shading: Option<ShadingMode>,
    spp: Option<u32>,
    max_depth: Option<u32>,
}

/// The renders a command asks for: one, or one for each value of the one option that
/// lists several.
fn variants(args: &RenderArgs) -> Result<Vec<Variant>> {
    let lists = [args.shading.len(), args.spp.len(), args.max_depth.len()];
    if lists.iter().filter(|&&n| n > 1).count() > 1 {
        bail!("only one of --shading, --spp and --max-depth may list several values");
    }
    let one = Variant {
        label: String::new(),
        shading: args.shading.first().copied(),
        spp: args.spp.first().copied(),
        max_depth: args.max_depth.first().copied(),
    };
    let variants: Vec<Variant> = if args.shading.len() > 1 {
        args.shading
            .iter()
            .map(|&mode| Variant {
                label: mode.name().to_string(),
                shading: Some(mode),
                ..one
            })
            .collect()
    } else if args.spp.len() > 1 {
        args.spp
            .iter()
            .map(|&spp| Variant {
                label: format!("{spp} spp"),
                spp: Some(spp),
                ..one
            })
            .collect()
    } else if args.max_depth.len() > 1 {
        args.max_depth
            .iter()
            .map(|&depth| Variant {
                label: format!("max depth {depth}"),
                max_depth: Some(depth),
                ..one
            })
            .collect()
    } else {
        vec![one]
    };
    if variants.len() > 1 {
        if args.crop.is_some() || args.tile.is_some() {
            bail!(
                "a montage (several values of one option) is one image: --crop and --tile do not apply"
            );
        }
        if !args.aov.is_empty() {
            bail!("a montage (several values of one option) has no --aov outputs");
        }
    }
    Ok(variants)
}

/// Renders each variant and writes them side by side, labelled, as one image.
fn render_montage(
    args: &RenderArgs,
    scene: &specula::Scene,
    options: &RenderOptions,
    variants: &[Variant],
    engine: &mut Engine,
    srgb: bool,
    format: image_io::OutputFormat,
) -> Result<()> {
    let start = Instant::now();
    let mut panels = Vec::with_capacity(variants.len());
    for variant in variants {
        let options = RenderOptions {
            shading: variant.shading,
            spp: variant.spp,
            max_depth: variant.max_depth,
            ..*options
        };
        let prepared = engine
            .prepare(scene, &options)
            .map_err(about_scene(args.scene.as_deref()))?;
        let (image, _) = engine
            .render(&prepared, &|_| {})
            .map_err(about_scene(args.scene.as_deref()))?;
        panels.push((variant.label.clone(), image));
    }
    let montage = super::montage::montage(&panels);
    image_io::write_image(&args.output, &montage, srgb, format)?;
    let labels: Vec<&str> = variants.iter().map(|v| v.label.as_str()).collect();
    eprintln!(
        "{}: {}x{}, a montage of {} ({}x{} each), {}; total {:.3} s",
        args.output.display(),
        montage.width,
        montage.height,
        labels.join(", "),
        panels[0].1.width,
        panels[0].1.height,
        engine.description(),
        start.elapsed().as_secs_f64()
    );
    if args.json {
        let summary = serde_json::json!({
            "width": montage.width,
            "height": montage.height,
            "panels": labels,
            "backend": engine.description(),
            "total_seconds": start.elapsed().as_secs_f64(),
            "outputs": [args.output.display().to_string()],
        });
        outln!("{summary}");
    }
    Ok(())
}

/// Options that would be ignored are refused, so that a user never believes they applied.
fn refuse_what_cannot_apply(args: &RenderArgs, format: image_io::OutputFormat) -> Result<()> {
    let float = matches!(
        format,
        image_io::OutputFormat::Exr | image_io::OutputFormat::Hdr
    );
    if float && (args.srgb || args.linear) {
        let flag = if args.srgb { "--srgb" } else { "--linear" };
        bail!(
            "{}: {flag} chooses a PNG's encoding; EXR and HDR files always hold linear values",
            args.output.display()
        );
    }
    if args.backend == Backend::Cpu && args.device.is_some() {
        bail!("--device picks a Vulkan device; --backend cpu uses none");
    }
    // A render that cannot be written is refused before it starts, not after.
    if let Some(folder) = args.output.parent().filter(|f| !f.as_os_str().is_empty())
        && !folder.is_dir()
    {
        bail!(
            "{}: the folder {} does not exist",
            args.output.display(),
            folder.display()
        );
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

/// Where the time of a render went, from the command's start to the file written.
struct Times {
    /// Reading and checking the scene and its files.
    load: Duration,
    /// The BVH builds and the flat arrays (and the upload, on a GPU).
    build: Duration,
    /// The frame and its outputs.
    render: Duration,
    /// Encoding and writing every output.
    write: Duration,
    total: Duration,
}

fn print_summary(
    output: &Path,
    prepared: &specula::PreparedScene,
    backend: &str,
    stats: &RenderStats,
    times: &Times,
) {
    let mrays = stats.primary_rays as f64 / stats.seconds.max(1e-9) / 1e6;
    let gpu = stats
        .gpu_seconds
        .map(|s| format!(" (GPU {s:.3} s)"))
        .unwrap_or_default();
    let c = prepared.crop();
    let size = if (c.width(), c.height()) == (prepared.width(), prepared.height()) {
        format!("{}x{}", prepared.width(), prepared.height())
    } else {
        format!(
            "{}x{} at ({}, {}) of {}x{}",
            c.width(),
            c.height(),
            c.x0,
            c.y0,
            prepared.width(),
            prepared.height()
        )
    };
    let s = |d: Duration| d.as_secs_f64();
    eprintln!(
        "{}: {size}, {} spp, {backend}; load {:.3} s, build {:.3} s, render {:.3} s{gpu}, write {:.3} s, total {:.3} s; {mrays:.2} Mrays/s (camera rays)",
        output.display(),
        prepared.spp(),
        s(times.load),
        s(times.build),
        s(times.render),
        s(times.write),
        s(times.total),
    );
}
