//! Specula: a ray tracer with the classic OpenGL lighting model, a Vulkan compute backend
//! and a CPU reference renderer that agree within a stated tolerance.
//!
//! A [`scene::Scene`] (loaded from TOML or glTF, or built in code) is flattened by
//! [`prepared::prepare`] into the arrays both backends read; [`cpu::render`] and
//! [`gpu::Renderer`] turn those into an [`image_io::Image`]. [`render`] does all of it
//! in one call:
//!
//! ```no_run
//! let scene = specula::Scene::load(std::path::Path::new("scene.toml"))?;
//! let (image, _stats) = specula::render(&scene, &Default::default(), specula::Backend::Auto)?;
//! specula::image_io::write_png(std::path::Path::new("out.png"), &image, scene.render.srgb)?;
//! # Ok::<(), specula::Error>(())
//! ```

pub mod bench;
pub mod bvh;
pub mod compare;
pub mod cpu;
pub mod error;
pub mod gpu;
pub mod image_io;
pub mod layout;
pub mod prepared;
pub mod sampling;
pub mod scene;
pub mod shading;
pub mod texture;
pub mod tiles;

pub use error::{Error, Result};
pub use image_io::Image;
pub use prepared::{PreparedScene, RenderOptions, prepare};
pub use scene::Scene;

/// Which renderer [`render`] uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Backend {
    /// A hardware Vulkan device when one can be used, else the CPU backend (which is
    /// faster than a Vulkan implementation running on the same processor).
    #[default]
    Auto,
    /// The Vulkan compute backend on the preferred device; an error without one.
    Gpu,
    /// The CPU reference renderer.
    Cpu,
}

/// Renders `scene` with `options` on `backend`: the image (of the crop, when the options
/// ask for one) in linear RGB, and what the render measured.
pub fn render(
    scene: &Scene,
    options: &RenderOptions,
    backend: Backend,
) -> Result<(Image, RenderStats)> {
    let prepared = prepare(scene, options)?;
    let gpu = match backend {
        Backend::Cpu => None,
        Backend::Gpu => Some(gpu::Renderer::new(&Default::default())?),
        Backend::Auto => gpu::Renderer::for_auto(&Default::default()).ok().flatten(),
    };
    match gpu {
        Some(mut renderer) => renderer.render(&prepared),
        None => Ok(cpu::render(&prepared, &|_| {})),
    }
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
