//! The command line: clap definitions and one module per group of subcommands, each on
//! the library's public API.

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

mod bench;
mod images;
mod info;
mod montage;
mod previews;
mod render;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Result, bail};
use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
use clap::{CommandFactory, Parser, Subcommand, ValueEnum};

use specula::BvhPreset;
use specula::Scene;
use specula::bench::{BenchBackend, Workload};
use specula::scene::{self, ShadingMode};
use specula::units::human_bytes;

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
    /// Render a scene (the built-in default when none is given) to a PNG, EXR or HDR image.
    Render(render::RenderArgs),
    /// Print a scene's triangles, lights, materials, bounds and BVH statistics.
    Info {
        /// A .toml, .gltf or .glb scene, or `default` for the built-in one.
        scene: PathBuf,
        /// BVH build preset.
        #[arg(long, value_parser = choice::<BvhPreset>(), default_value = "auto")]
        bvh: BvhPreset,
        /// Let the scene read files from DIR too. Repeatable.
        #[arg(long, value_name = "DIR")]
        allow_path: Vec<PathBuf>,
        /// Print the same as one JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
    /// List the Vulkan devices and their limits.
    Devices {
        /// Print the same as a JSON array on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Measure ray throughput of both backends on standard workloads.
    Bench(bench::BenchArgs),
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
        /// Print the figures as one JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Put the pieces of a frame rendered with --crop or --tile together into one PNG,
    /// checking that they belong to the same scene, size, settings and backend.
    Merge {
        /// PNGs written by `specula render --crop/--tile`.
        #[arg(required = true)]
        pieces: Vec<PathBuf>,
        #[arg(short, long)]
        output: PathBuf,
        /// Print a JSON summary on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Print a built-in scene as TOML.
    Scene {
        #[arg(value_enum)]
        name: BuiltinScene,
    },
    /// Print a shell completion script: `specula completions bash > ~/.local/share/bash-completion/completions/specula`.
    Completions {
        #[arg(value_enum)]
        shell: clap_complete::Shell,
    },
    /// Print the manual page (roff) of specula, or of one subcommand:
    /// `specula man render > specula-render.1 && man ./specula-render.1`.
    Man {
        /// A subcommand, for its own page (specula-render(1), ...).
        command: Option<String>,
    },
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum BuiltinScene {
    /// The default scene `specula render` shows.
    Default,
}

/// A library enum the command line takes by name: clap lists the names, suggests the
/// nearest to a mistyped one, and shows each one's help.
trait Choice: Copy + Send + Sync + 'static {
    const ALL: &'static [Self];
    fn name(self) -> &'static str;
    fn help(self) -> &'static str;
}

/// The value parser of a [`Choice`].
fn choice<T: Choice>() -> impl TypedValueParser<Value = T> {
    let names = T::ALL
        .iter()
        .map(|&value| PossibleValue::new(value.name()).help(value.help()));
    PossibleValuesParser::new(names).map(|name| {
        T::ALL
            .iter()
            .copied()
            .find(|value| value.name() == name)
            .expect("PossibleValuesParser admits only these names")
    })
}

impl Choice for BvhPreset {
    const ALL: &'static [BvhPreset] = &{
        let mut all = [BvhPreset::Auto; 7];
        let mut i = 0;
        while i < BvhPreset::ALL.len() {
            all[i + 1] = BvhPreset::ALL[i];
            i += 1;
        }
        all
    };

    fn name(self) -> &'static str {
        BvhPreset::name(self)
    }

    fn help(self) -> &'static str {
        match self {
            BvhPreset::Auto => "fast below half a million triangles, very-fast from there",
            BvhPreset::Fastest => "the quickest build",
            BvhPreset::VerySlow => "the slowest build and, with spatial splits, the best tree",
            _ => "",
        }
    }
}

impl Choice for ShadingMode {
    const ALL: &'static [ShadingMode] = &ShadingMode::ALL;

    fn name(self) -> &'static str {
        ShadingMode::name(self)
    }

    fn help(self) -> &'static str {
        match self {
            ShadingMode::Flat => "one colour per triangle, from its centroid and face normal",
            ShadingMode::Gouraud => "the model at the vertices, colours interpolated",
            ShadingMode::Phong => "normals interpolated, the model evaluated per pixel",
        }
    }
}

impl Choice for specula::Backend {
    const ALL: &'static [specula::Backend] = &[
        specula::Backend::Auto,
        specula::Backend::Gpu,
        specula::Backend::Cpu,
    ];

    fn name(self) -> &'static str {
        match self {
            specula::Backend::Auto => "auto",
            specula::Backend::Gpu => "gpu",
            specula::Backend::Cpu => "cpu",
        }
    }

    fn help(self) -> &'static str {
        match self {
            specula::Backend::Auto => {
                "a hardware GPU when one is present, otherwise the CPU backend (with a warning when there is no Vulkan device at all); a Vulkan device that runs on the processor (lavapipe) only with --backend gpu or --device"
            }
            specula::Backend::Gpu => "the Vulkan compute backend; fails when no device is present",
            specula::Backend::Cpu => "the CPU reference renderer",
        }
    }
}

impl Choice for Workload {
    const ALL: &'static [Workload] = &Workload::ALL;

    fn name(self) -> &'static str {
        Workload::name(self)
    }

    fn help(self) -> &'static str {
        match self {
            Workload::Primary => "a closest-hit camera ray through each pixel centre",
            Workload::Shadow => "an any-hit ray from each camera hit to each light",
            Workload::Random => "closest-hit rays from random points in random directions",
            Workload::Render => "the whole frame, shading included",
        }
    }
}

impl Choice for BenchBackend {
    const ALL: &'static [BenchBackend] = &BenchBackend::ALL;

    fn name(self) -> &'static str {
        BenchBackend::name(self)
    }

    fn help(self) -> &'static str {
        match self {
            BenchBackend::Cpu => "the CPU reference renderer",
            BenchBackend::Gpu => "the Vulkan compute backend on the preferred device",
        }
    }
}

/// The one line an error prints: each cause in the chain, outermost first, and the
/// library's errors with the flags they are about named.
pub fn error_message(error: &anyhow::Error) -> String {
    error
        .chain()
        .map(|cause| match cause.downcast_ref::<specula::Error>() {
            Some(e) => library_error(e),
            None => cause.to_string(),
        })
        .map(|part| shortened(&part.replace('\n', " ")))
        .collect::<Vec<_>>()
        .join(": ")
}

/// Longest part of an error message: a cause that quotes its input (an unknown key, a
/// value) is cut there, so that a huge input is not echoed whole.
const MAX_CAUSE_CHARS: usize = 400;

fn shortened(text: &str) -> String {
    match text.char_indices().nth(MAX_CAUSE_CHARS) {
        Some((end, _)) => format!("{}…", &text[..end]),
        None => text.to_string(),
    }
}

/// Maps a library error of preparing or rendering `scene` to one that names the scene
/// file, unless the error names a file of its own.
fn about_scene(scene: Option<&Path>) -> impl Fn(specula::Error) -> anyhow::Error + '_ {
    move |error| match error {
        specula::Error::Scene { .. }
        | specula::Error::OutsideScene { .. }
        | specula::Error::Io { .. } => error.into(),
        other => {
            let name = match scene.filter(|p| p.as_os_str() != "default") {
                Some(path) => path.display().to_string(),
                None => "the default scene".to_string(),
            };
            anyhow::Error::new(other).context(name)
        }
    }
}

/// A library error as the command line words it.
fn library_error(error: &specula::Error) -> String {
    use specula::{Error, Setting};
    match error {
        Error::Setting { setting, message } => {
            let flag = match setting {
                Setting::Crop => "--crop",
                Setting::Tile => "--tile",
                Setting::Spp => "--spp",
                Setting::MaxDepth => "--max-depth",
            };
            format!("{flag} {message}")
        }
        Error::MemoryLimit {
            estimate,
            limit,
            cap: specula::MemoryCap::MaxMemory,
        } => format!(
            "{estimate} need about {}, more than --max-memory {}",
            human_bytes(estimate.total()),
            human_bytes(*limit)
        ),
        Error::TooLargeForDevice(message) => format!("{message}; use --backend cpu"),
        Error::OutsideScene { .. } => {
            format!("{error} (--allow-path DIR lets a scene read from DIR)")
        }
        Error::NoSuchDevice { wanted, found } => {
            format!("--device {wanted}: no such device ({found} found; see `specula devices`)")
        }
        other => other.to_string(),
    }
}

pub fn run(args: Args) -> Result<ExitCode> {
    match args.command {
        Command::Render(r) => render::render(r),
        Command::Info {
            scene,
            bvh,
            allow_path,
            json,
        } => info::info(&scene, bvh, &allow_path, json),
        Command::Devices { json } => info::devices(json),
        Command::Bench(b) => bench::bench(b),
        Command::Diff {
            a,
            b,
            heatmap,
            threshold,
            allow,
            json,
        } => {
            return Ok(images::diff(
                &a,
                &b,
                heatmap.as_deref(),
                threshold,
                allow,
                json,
            ));
        }
        Command::Merge {
            pieces,
            output,
            json,
        } => images::merge(&pieces, &output, json),
        Command::Scene { name } => {
            match name {
                BuiltinScene::Default => out!("{}", scene::builtin::DEFAULT_SCENE_TOML),
            }
            Ok(())
        }
        Command::Completions { shell } => {
            let mut script = Vec::new();
            clap_complete::generate(shell, &mut Args::command(), "specula", &mut script);
            write_stdout(&script)
        }
        Command::Man { command } => {
            let top = Args::command();
            let page_of = match &command {
                None => top,
                Some(name) => {
                    let Some(sub) = top.find_subcommand(name) else {
                        let names: Vec<&str> =
                            top.get_subcommands().map(|c| c.get_name()).collect();
                        bail!(
                            "specula man {name}: no such subcommand (one of {})",
                            names.join(", ")
                        );
                    };
                    // The page of `specula render` is specula-render(1), as the top
                    // page's SEE ALSO names it.
                    let sub = sub.clone();
                    let title = format!("specula-{}", sub.get_name());
                    sub.name(title).version(env!("CARGO_PKG_VERSION"))
                }
            };
            let mut page = Vec::new();
            clap_mangen::Man::new(page_of).render(&mut page)?;
            write_stdout(&page)
        }
    }
    .map(|()| ExitCode::SUCCESS)
}

/// Writes `bytes` to stdout; a closed pipe is not an error.
fn write_stdout(bytes: &[u8]) -> Result<()> {
    use std::io::Write as _;
    match std::io::stdout().lock().write_all(bytes) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(e.into()),
        _ => Ok(()),
    }
}

/// Loads the scene at `path`: the built-in default scene when there is none or it is
/// `default`, as `specula bench` names it.
fn load_scene(
    path: Option<&Path>,
    camera: Option<usize>,
    allowed: &[PathBuf],
    max_memory: Option<u64>,
) -> Result<Scene> {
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
            if camera.is_some() && !is_gltf {
                bail!(
                    "{}: --camera picks a glTF camera; this is not a glTF file",
                    path.display()
                )
            }
            let options = scene::LoadOptions {
                allowed_folders: allowed.to_vec(),
                camera,
                max_memory,
            };
            Scene::load_with(path, &options)?
        }
    };
    Ok(scene)
}

/// Shows what a loader rendered around. `render` shows it once the scene is prepared, so
/// that a scene refused there gets its one line of error alone.
fn print_warnings(scene: &Scene) {
    for warning in &scene.warnings {
        eprintln!("warning: {warning}");
    }
}
