//! The library's error type: every failure a user can cause, with the context to fix it.

use std::path::{Path, PathBuf};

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
    /// A scene file is malformed or describes something impossible.
    #[error("{}: {message}", path.display())]
    Scene { path: PathBuf, message: String },
    /// A render parameter is impossible (a zero size, a frame buffer too large, ...).
    #[error("{0}")]
    Parameter(String),
    /// The Vulkan backend could not start or failed while rendering.
    #[error("Vulkan: {0}")]
    Gpu(String),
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
}

pub type Result<T, E = Error> = std::result::Result<T, E>;
