//! Specula: a ray tracer with the classic OpenGL lighting model, a Vulkan compute backend
//! and a CPU reference renderer that agree within a stated tolerance.
//!
//! A [`scene::Scene`] (loaded from TOML or glTF, or built in code) is flattened by
//! [`prepared::prepare`] into the arrays both backends read; [`cpu::render`] and
//! [`gpu::Renderer`] turn those into an [`image_io::Image`].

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
