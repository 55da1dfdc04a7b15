//! The backend interface: the CPU reference or a Vulkan device, chosen once, and every
//! render and trace that goes through it. [`crate::render`], the command line and the
//! benchmark harness all use it; each backend's own code lives in `cpu/` and `gpu/`.

use crate::RenderStats;
use crate::abi::{Aov, GpuRay, GpuRayHit, Query};
use crate::error::Error;
use crate::gpu::{self, ContextOptions, TraceStats};
use crate::image_io::Image;
use crate::prepare::{PreparedScene, RenderOptions, prepare};
use crate::scene::Scene;

/// Which backend [`Engine::new`] starts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Backend {
    /// A hardware Vulkan device when one can be used, else the CPU backend (which is
    /// faster than a Vulkan implementation running on the same processor). A device
    /// named in [`ContextOptions::device`] is used whatever its kind.
    #[default]
    Auto,
    /// The Vulkan compute backend on the preferred (or named) device; an error without
    /// one.
    Gpu,
    /// The CPU reference renderer.
    Cpu,
}

/// A started backend.
pub enum Engine {
    /// The CPU reference renderer, on rayon's threads. `fallback` says why [`Backend::Auto`]
    /// found no Vulkan device at all, where it did not.
    Cpu { fallback: Option<Error> },
    /// The Vulkan compute backend (boxed: its context is large beside the CPU's nothing).
    Gpu(Box<gpu::Renderer>),
}

impl Engine {
    /// Starts `backend`; `device` says which Vulkan device and how to drive it.
    pub fn new(backend: Backend, device: &ContextOptions) -> Result<Engine, Error> {
        Ok(match backend {
            Backend::Cpu => Engine::Cpu { fallback: None },
            Backend::Gpu => Engine::Gpu(Box::new(gpu::Renderer::new(device)?)),
            Backend::Auto if device.device.is_some() => {
                Engine::Gpu(Box::new(gpu::Renderer::new(device)?))
            }
            Backend::Auto => match gpu::Renderer::for_auto(device) {
                Ok(Some(renderer)) => Engine::Gpu(Box::new(renderer)),
                Ok(None) => Engine::Cpu { fallback: None },
                Err(e) => Engine::Cpu { fallback: Some(e) },
            },
        })
    }

    /// Whether the renders run on a Vulkan device.
    pub fn is_gpu(&self) -> bool {
        matches!(self, Engine::Gpu(_))
    }

    /// Why [`Backend::Auto`] renders on the CPU for want of any Vulkan device, where so.
    pub fn fallback(&self) -> Option<&Error> {
        match self {
            Engine::Cpu { fallback } => fallback.as_ref(),
            Engine::Gpu(_) => None,
        }
    }

    /// The backend and its device, as reports name it: `gpu (llvmpipe ...)`, or `cpu (2
    /// threads, avx2)`.
    pub fn description(&self) -> String {
        match self {
            Engine::Gpu(renderer) => format!("gpu ({})", renderer.context().info.name),
            Engine::Cpu { .. } => format!(
                "cpu ({} threads, {})",
                rayon::current_num_threads(),
                crate::cpu::simd::name(crate::cpu::simd::level())
            ),
        }
    }

    /// [`prepare`] for this backend: only its own tree is built, which saves the other's
    /// build and memory.
    pub fn prepare(&self, scene: &Scene, options: &RenderOptions) -> Result<PreparedScene, Error> {
        prepare(
            scene,
            &RenderOptions {
                gpu_only: self.is_gpu(),
                cpu_only: !self.is_gpu(),
                ..*options
            },
        )
    }

    /// Renders the image; `progress` is told the rows done (the CPU backend only).
    pub fn render(
        &mut self,
        scene: &PreparedScene,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<(Image, RenderStats), Error> {
        match self {
            Engine::Gpu(renderer) => renderer.render(scene),
            Engine::Cpu { .. } => Ok(crate::cpu::render(scene, progress)),
        }
    }

    /// Renders each of `outputs` (the image, [`Aov::Color`], or those beside it), the
    /// scene uploaded once on a GPU. `progress` is told the rows done of the image.
    pub fn render_outputs(
        &mut self,
        scene: &PreparedScene,
        outputs: &[Aov],
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<Vec<(Image, RenderStats)>, Error> {
        match self {
            Engine::Gpu(renderer) => renderer.render_aovs(scene, outputs),
            Engine::Cpu { .. } => Ok(outputs
                .iter()
                .map(|&aov| match aov {
                    Aov::Color => crate::cpu::render(scene, progress),
                    aov => {
                        let start = std::time::Instant::now();
                        let image = crate::cpu::render_aov(scene, aov);
                        let stats = RenderStats {
                            seconds: start.elapsed().as_secs_f64(),
                            gpu_seconds: None,
                            primary_rays: image.width as u64 * image.height as u64,
                        };
                        (image, stats)
                    }
                })
                .collect()),
        }
    }

    /// Traces `rays` through `scene` for `query`, one hit for each ray into `hits`. The
    /// stats' wall time is the trace's alone on the CPU, and counts the rays' upload and
    /// the hits' read-back on a GPU.
    pub fn trace_into(
        &mut self,
        scene: &PreparedScene,
        rays: &[GpuRay],
        query: Query,
        hits: &mut [GpuRayHit],
    ) -> Result<TraceStats, Error> {
        match self {
            Engine::Gpu(renderer) => {
                let (found, stats) = renderer.trace(scene, rays, query)?;
                hits.copy_from_slice(&found);
                Ok(stats)
            }
            Engine::Cpu { .. } => {
                let start = std::time::Instant::now();
                crate::cpu::trace_into(scene, rays, query, hits);
                Ok(TraceStats {
                    wall_seconds: start.elapsed().as_secs_f64(),
                    gpu_seconds: None,
                    scheme: None,
                })
            }
        }
    }
}
