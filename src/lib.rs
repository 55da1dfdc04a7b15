//! Specula: a ray tracer with the classic OpenGL lighting model, a Vulkan compute backend
//! and a CPU reference renderer that agree within a stated tolerance.
//!
//! A [`Scene`] (loaded from TOML or glTF with [`Scene::load`], or built in code) is
//! flattened by [`prepare()`] into the arrays both backends read, and an [`Engine`] (the
//! CPU reference or a Vulkan device, chosen by [`Backend`]) renders it into an
//! [`Image`] or traces rays through it. [`render()`] does all of it in one call:
//!
//! ```no_run
//! let scene = specula::Scene::load(std::path::Path::new("scene.toml"))?;
//! let (image, _stats) = specula::render(&scene, &Default::default(), specula::Backend::Auto)?;
//! specula::image_io::write_png(std::path::Path::new("out.png"), &image, scene.render.srgb)?;
//! # Ok::<(), specula::Error>(())
//! ```
//!
//! The layers point one way: [`scene`] → `bvh` (every tree built) → `prepare` (the flat
//! arrays, `abi` their layout) → the backends `cpu` and [`gpu`] → [`Engine`] and
//! [`render()`] → the command line and [`bench`](mod@bench).

mod abi;
pub mod bench;
mod bvh;
pub mod compare;
mod cpu;
mod engine;
mod error;
pub mod gpu;
pub mod image_io;
pub mod memory;
pub mod output;
mod prepare;
pub mod scene;
pub mod tiles;
pub mod units;

#[cfg(test)]
mod test_support;

pub use abi::{Aov, GpuRay, GpuRayHit, HitKind, Query, TraceScheme, Walk};
pub use bvh::BvhPreset;
pub use engine::{Backend, Engine};
pub use error::{Error, MemoryCap, MemoryEstimate, Result, Setting};
pub use image_io::Image;
pub use prepare::{Crop, MAX_PIXELS, PreparedScene, RenderOptions, TreeStats, prepare};
pub use scene::Scene;

/// Renders `scene` with `options` on `backend`: the image (of the crop, when the options
/// ask for one) in linear RGB, and what the render measured.
pub fn render(
    scene: &Scene,
    options: &RenderOptions,
    backend: Backend,
) -> Result<(Image, RenderStats)> {
    let mut engine = Engine::new(backend, &Default::default())?;
    let prepared = engine.prepare(scene, options)?;
    engine.render(&prepared, &|_| {})
}

/// What a render measured.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RenderStats {
    /// Wall time of the render, from prepared scene to image in host memory.
    pub seconds: f64,
    /// Device time from timestamp queries (GPU backend only).
    pub gpu_seconds: Option<f64>,
    /// Camera rays traced (pixels × samples per pixel).
    pub primary_rays: u64,
}

/// The README's Rust examples, compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
