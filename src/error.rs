//! The library's error type: every failure a user can cause, with the context to fix it.
//! Messages speak of the library (what is wrong and the numbers); the command line adds
//! its flags' names where it maps an error to a flag.

use std::path::{Path, PathBuf};

use crate::units::human_bytes;

/// Everything that can go wrong between a scene file and an image.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read or written. The I/O error is part of the message, not a
    /// source of it, so that a chain printed with `{:#}` names it once.
    #[error("{}: {error}", path.display())]
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
    /// A scene file (or a scene built in code, named by its source) is malformed or
    /// describes something impossible.
    #[error("{}: {message}", path.display())]
    Scene { path: PathBuf, message: String },
    /// A scene names a file outside the folders it may read from: its own, and those
    /// [`LoadOptions::allowed_folders`](crate::scene::LoadOptions::allowed_folders) adds.
    #[error(
        "{}: \"{}\" lies outside the scene's folder {} and the folders allowed",
        source_file.display(),
        path.display(),
        folder.display()
    )]
    OutsideScene {
        source_file: PathBuf,
        path: PathBuf,
        folder: PathBuf,
    },
    /// A render setting is out of range: `message` starts with the value given.
    #[error("{setting} {message}")]
    Setting { setting: Setting, message: String },
    /// The frame buffer, the BVH and the textures would need more host memory than
    /// [`RenderOptions::max_memory`](crate::RenderOptions::max_memory) allows, or than the
    /// process has available.
    #[error(
        "{estimate} need about {}, more than {}",
        human_bytes(estimate.total()),
        match cap {
            MemoryCap::MaxMemory => format!("the limit of {}", human_bytes(*limit)),
            MemoryCap::Available => format!("the {} of memory available", human_bytes(*limit)),
        }
    )]
    MemoryLimit {
        estimate: MemoryEstimate,
        /// The limit, in bytes.
        limit: u64,
        cap: MemoryCap,
    },
    /// Any other impossible parameter (a zero size, a frame buffer too large, ...).
    #[error("{0}")]
    Parameter(String),
    /// The scene or its image does not fit the Vulkan device: one of its limits or its
    /// memory. (The CPU backend has neither.)
    #[error("{0}")]
    TooLargeForDevice(String),
    /// No Vulkan device matches the one asked for (an index or part of a name) among the
    /// `found` with a compute queue.
    #[error("no Vulkan device matches {wanted:?} ({found} found)")]
    NoSuchDevice { wanted: String, found: usize },
    /// The Vulkan backend could not start or failed while rendering.
    #[error("Vulkan: {0}")]
    Gpu(String),
}

/// What a render is estimated to need in host memory, before anything is allocated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MemoryEstimate {
    pub frame_bytes: u64,
    pub pixels: u64,
    pub bvh_bytes: u64,
    pub triangles: u64,
    pub texture_bytes: u64,
    pub texels: u64,
}

impl MemoryEstimate {
    pub fn total(&self) -> u64 {
        self.frame_bytes + self.bvh_bytes + self.texture_bytes
    }
}

impl std::fmt::Display for MemoryEstimate {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "the frame buffer ({} for {} pixels), the BVH ({} for {} triangles) and the textures ({} for {} texels)",
            human_bytes(self.frame_bytes),
            self.pixels,
            human_bytes(self.bvh_bytes),
            self.triangles,
            human_bytes(self.texture_bytes),
            self.texels
        )
    }
}

/// Which limit an [`Error::MemoryLimit`] met.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MemoryCap {
    /// [`RenderOptions::max_memory`](crate::RenderOptions::max_memory).
    MaxMemory,
    /// What the process has available: free memory, its cgroup's limit or its
    /// address-space limit, whichever is least.
    Available,
}

/// A render setting an [`Error::Setting`] is about: a field of
/// [`RenderOptions`](crate::RenderOptions), or a piece of a frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Setting {
    /// `RenderOptions::crop`.
    Crop,
    /// A tile of the frame ([`Crop::tile`](crate::Crop::tile)).
    Tile,
    /// `RenderOptions::spp`.
    Spp,
    /// `RenderOptions::max_depth`.
    MaxDepth,
}

impl std::fmt::Display for Setting {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Setting::Crop => "crop",
            Setting::Tile => "tile",
            Setting::Spp => "spp",
            Setting::MaxDepth => "max_depth",
        })
    }
}

impl Error {
    pub fn scene(path: &Path, message: impl Into<String>) -> Error {
        Error::Scene {
            path: path.to_path_buf(),
            message: message.into(),
        }
    }

    pub fn io(path: &Path, error: std::io::Error) -> Error {
        Error::Io {
            path: path.to_path_buf(),
            error,
        }
    }

    pub(crate) fn setting(setting: Setting, message: impl Into<String>) -> Error {
        Error::Setting {
            setting,
            message: message.into(),
        }
    }
}

pub type Result<T, E = Error> = std::result::Result<T, E>;
