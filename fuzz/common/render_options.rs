//! The `render_options` fuzz target's input and what it does with it, shared with the
//! corpus replay in tests/it/fuzz_regressions.rs (both include this file with `#[path]`).
//!
//! The input is a [`specula::RenderOptions`] (the numbers the command line's `--width`,
//! `--height`, `--spp`, `--max-depth`, `--crop`, `--tile`, `--max-memory` and the like map
//! onto) applied to the built-in default scene or a tiny TOML one through
//! [`specula::prepare`]; a small enough render then runs on the CPU. Errors are fine;
//! panics and aborts are bugs.

use std::path::Path;

use arbitrary::{Arbitrary, Unstructured};
use specula::{BvhPreset, Crop, RenderOptions, Scene};

/// Largest render, in pixels of the crop, and samples per pixel, that the target traces.
const MAX_RENDER_PIXELS: u64 = 64 * 64;
const MAX_RENDER_SPP: u32 = 4;

/// Small scenes with what makes a render's cost depend on the options: reflections and
/// refractions (`max_depth`), an area light's samples, a texture-less mesh, a plane.
const TINY_SCENES: [&str; 3] = [
    r#"
[camera]
width = 8
height = 6
[[material]]
name = "glass"
transparency = [0.9, 0.9, 0.9]
reflectivity = [0.1, 0.1, 0.1]
ior = 1.5
fresnel = true
[[sphere]]
center = [0.0, 0.0, 0.0]
radius = 1.0
material = "glass"
[[plane]]
normal = [0.0, 1.0, 0.0]
d = 1.0
[[light]]
position = [1.0, 2.0, 3.0, 1.0]
"#,
    r#"
[camera]
projection = "orthographic"
half_height = 2.0
width = 1
height = 1
[render]
max_depth = 16
[[area_light]]
shape = "rect"
corner = [-1.0, 2.0, -1.0]
edge_u = [2.0, 0.0, 0.0]
edge_v = [0.0, 0.0, 2.0]
samples = 4
[[mesh]]
positions = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]
indices = [[0, 1, 2]]
"#,
    "",
];

/// A number the way the command line could give it: an edge of the type's range or of
/// the renderer's limits, a small value, or any.
#[derive(Arbitrary, Debug, Clone, Copy)]
pub enum Number {
    Edge(u8),
    Small(u8),
    Any(u32),
}

const EDGES: [u64; 22] = [
    0,
    1,
    2,
    3,
    16,
    17,
    64,
    65,
    4096,
    16384,
    32768,
    32769,
    65535,
    65536,
    65537,
    1 << 30,
    (1 << 31) - 1,
    1 << 31,
    (1 << 32) - 1,
    1 << 32,
    1 << 62,
    u64::MAX,
];

impl Number {
    fn u64(self) -> u64 {
        match self {
            Number::Edge(i) => EDGES[i as usize % EDGES.len()],
            Number::Small(n) => u64::from(n),
            Number::Any(n) => u64::from(n),
        }
    }

    /// As a `u32` the command line would parse: the edges past `u32::MAX` saturate.
    fn u32(self) -> u32 {
        u32::try_from(self.u64()).unwrap_or(u32::MAX)
    }
}

#[derive(Arbitrary, Debug)]
pub enum CropChoice {
    Whole,
    /// `--crop x0,y0,x1,y1`.
    Rect([Number; 4]),
    /// `--tile index/count`, through [`Crop::tile`]; an error there ends the input.
    Tile {
        index: Number,
        count: Number,
    },
}

#[derive(Arbitrary, Debug)]
pub enum SceneChoice {
    Default,
    /// One of [`TINY_SCENES`], modulo their count.
    Tiny(u8),
}

#[derive(Arbitrary, Debug)]
pub struct Input {
    scene: SceneChoice,
    width: Option<Number>,
    height: Option<Number>,
    spp: Option<Number>,
    max_depth: Option<Number>,
    crop: CropChoice,
    /// In bytes; `Number`'s edges reach past `u32::MAX` here.
    max_memory: Option<Number>,
    shading: Option<u8>,
    bvh_preset: u8,
    gpu_only: bool,
    cpu_only: bool,
}

impl Input {
    /// The input libFuzzer's bytes stand for, or `None` where they decode to none.
    pub fn decode(data: &[u8]) -> Option<Input> {
        Input::arbitrary_take_rest(Unstructured::new(data)).ok()
    }

    fn scene(&self) -> Result<Scene, specula::Error> {
        match self.scene {
            SceneChoice::Default => specula::scene::builtin::default_scene(),
            SceneChoice::Tiny(i) => specula::scene::toml::parse(
                TINY_SCENES[i as usize % TINY_SCENES.len()],
                Path::new("tiny.toml"),
                &std::env::temp_dir(),
            ),
        }
    }

    /// The options, or `None` where the tile is refused.
    fn options(&self, scene: &Scene) -> Option<RenderOptions> {
        let width = self.width.map(Number::u32);
        let height = self.height.map(Number::u32);
        let crop = match &self.crop {
            CropChoice::Whole => None,
            CropChoice::Rect([x0, y0, x1, y1]) => Some(Crop {
                x0: x0.u32(),
                y0: y0.u32(),
                x1: x1.u32(),
                y1: y1.u32(),
            }),
            CropChoice::Tile { index, count } => Some(
                Crop::tile(
                    index.u32(),
                    count.u32(),
                    width.unwrap_or(scene.width),
                    height.unwrap_or(scene.height),
                )
                .ok()?,
            ),
        };
        let presets: Vec<BvhPreset> = std::iter::once(BvhPreset::Auto)
            .chain(BvhPreset::ALL)
            .collect();
        Some(RenderOptions {
            width,
            height,
            shading: self
                .shading
                .map(|s| specula::scene::ShadingMode::ALL[s as usize % 3]),
            spp: self.spp.map(Number::u32),
            max_depth: self.max_depth.map(Number::u32),
            crop,
            max_memory: self.max_memory.map(Number::u64),
            bvh_preset: presets[self.bvh_preset as usize % presets.len()],
            gpu_only: self.gpu_only,
            cpu_only: self.cpu_only,
        })
    }
}

/// What the target does with libFuzzer's bytes: `Ok` where the options were accepted
/// (and a small render ran), the first error otherwise (the fuzzer only looks for
/// panics; the corpus replay checks that seeds still reach what they were made for).
pub fn run(data: &[u8]) -> Result<(), String> {
    let input = Input::decode(data).ok_or("the bytes decode to no input")?;
    let scene = input.scene().map_err(|e| e.to_string())?;
    let options = input.options(&scene).ok_or("the tile is refused")?;
    let prepared = specula::prepare(&scene, &options).map_err(|e| e.to_string())?;
    let (width, height) = (
        options.width.unwrap_or(scene.width),
        options.height.unwrap_or(scene.height),
    );
    // The crop prepare accepted, or the whole frame.
    let crop = options.crop.unwrap_or(Crop {
        x0: 0,
        y0: 0,
        x1: width,
        y1: height,
    });
    let pixels = u64::from(crop.width()) * u64::from(crop.height());
    if pixels <= MAX_RENDER_PIXELS && options.spp.unwrap_or(1) <= MAX_RENDER_SPP {
        specula::Engine::Cpu { fallback: None }
            .render(&prepared, &|_| {})
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}
