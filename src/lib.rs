//! Specula: a ray tracer with the classic OpenGL lighting model, a Vulkan compute backend
//! and a CPU reference renderer that agree within a stated tolerance.
//!
//! A [`scene::Scene`] (loaded from TOML or glTF, or built in code) is flattened by
//! [`prepare()`] into the arrays both backends read; [`cpu::render`] and
//! [`gpu::Renderer`] turn those into an [`image_io::Image`]. [`render`] does all of it
//! in one call:
//!
//! ```no_run
//! let scene = specula::Scene::load(std::path::Path::new("scene.toml"))?;
//! let (image, _stats) = specula::render(&scene, &Default::default(), specula::Backend::Auto)?;
//! specula::image_io::write_png(std::path::Path::new("out.png"), &image, scene.render.srgb)?;
//! # Ok::<(), specula::Error>(())
//! ```

pub mod abi;
pub mod bench;
pub mod bvh;
pub mod compare;
pub mod cpu;
pub mod engine;
pub mod error;
pub mod gpu;
pub mod image_io;
pub mod prepare;
pub mod scene;
pub mod tiles;
pub mod units;

#[cfg(test)]
mod test_support;

pub use engine::{Backend, Engine};
pub use error::{Error, Result, Setting};
pub use image_io::Image;
pub use prepare::{Crop, PreparedScene, RenderOptions, prepare};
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
