//! What a scene may read, applied in one place that every loader goes through.
//!
//! A scene names other files: a TOML scene its textures and glTF meshes, a glTF file its
//! buffers and images. Scene files come from the internet and from other people, so each
//! of those files must resolve, after `..` and symbolic links, inside the folder of the
//! scene the user named (or a folder the user allows), must be a regular file (not a
//! device, a FIFO or a folder), and is read only up to a size fixed before reading.

use std::cell::Cell;
use std::io::Read;
use std::os::unix::fs::OpenOptionsExt;
use std::path::{Path, PathBuf};

use super::LoadOptions;
use crate::error::Error;
use crate::units::human_bytes;

/// Largest scene file (TOML, `.gltf` or `.glb`) read: a `.glb` carries its buffers.
pub const MAX_SCENE_FILE_BYTES: u64 = 4 << 30;

/// Largest encoded image file read as a texture.
pub const MAX_IMAGE_FILE_BYTES: u64 = 1 << 30;

/// Host bytes a texel takes from its decoding to the render, at the most: the decoder's
/// buffer (up to 12, for a floating-point RGB image), its conversion to 32-bit texels (4),
/// the texture (4) and the copy both backends read (4).
pub const LOADED_BYTES_PER_TEXEL: u64 = 24;

/// Host bytes a loaded vertex takes: position, normal (12 each) and texture coordinates.
pub const LOADED_BYTES_PER_VERTEX: u64 = 32;

/// Host bytes a triangle takes from its loading until its BVH is built and flattened
/// (the loaded mesh, obvhs's boxes, sort keys and nodes, then the triangle, index and
/// node arrays): the peak RSS growth of `specula info` on the million-triangle sample,
/// rounded up (docs/performance.md).
pub const BYTES_PER_TRIANGLE: u64 = 300;

/// The folders a scene's resources may come from, and the memory its loading may take.
#[derive(Debug)]
pub(crate) struct Resources {
    /// Canonical folders: the scene's own first, then those the user allows.
    roots: Vec<PathBuf>,
    /// Bytes the scene may take in memory, with the limit's description for messages.
    limit: Option<(u64, String)>,
    /// Bytes claimed so far by what was loaded.
    claimed: Cell<u64>,
}

impl Resources {
    /// The policy for the scene at `scene` read with `options`: its own folder and the
    /// folders allowed, within the memory limit given or available.
    pub(crate) fn for_scene(scene: &Path, options: &LoadOptions) -> Result<Resources, Error> {
        let folder = match scene.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        Resources::for_folder(folder, options)
    }

    /// The policy for resources relative to `folder`, as [`Resources::for_scene`].
    pub(crate) fn for_folder(folder: &Path, options: &LoadOptions) -> Result<Resources, Error> {
        let allowed = &options.allowed_folders;
        let limit = match (options.max_memory, crate::memory::available()) {
            (Some(set), Some(free)) if free < set => Some((
                free,
                format!("the {} of memory available", human_bytes(free)),
            )),
            (Some(set), _) => Some((set, format!("the limit of {}", human_bytes(set)))),
            (None, Some(free)) => Some((
                free,
                format!("the {} of memory available", human_bytes(free)),
            )),
            (None, None) => None,
        };
        let mut roots = Vec::with_capacity(1 + allowed.len());
        for dir in std::iter::once(folder).chain(allowed.iter().map(PathBuf::as_path)) {
            let canonical = dir.canonicalize().map_err(|e| Error::io(dir, e))?;
            if !canonical.is_dir() {
                return Err(Error::scene(dir, "is not a folder"));
            }
            roots.push(canonical);
        }
        Ok(Resources {
            roots,
            limit,
            claimed: Cell::new(0),
        })
    }

    /// Claims `bytes` more for `what` (a description, "image 3 (11000x11000)"); refuses
    /// when everything claimed would pass the memory limit. Called before the memory is
    /// allocated.
    pub(crate) fn claim(&self, bytes: u64, what: impl FnOnce() -> String) -> Result<(), String> {
        let total = self.claimed.get().saturating_add(bytes);
        if let Some((limit, described)) = &self.limit
            && total > *limit
        {
            return Err(format!(
                "{} needs about {} (the scene {} in all so far), more than {described}",
                what(),
                human_bytes(bytes),
                human_bytes(total)
            ));
        }
        self.claimed.set(total);
        Ok(())
    }

    /// Resolves `path` (relative to the current folder, or absolute) to a canonical path
    /// inside one of the roots. `source` is the file that names it, for messages.
    pub(crate) fn resolve(&self, source: &Path, path: &Path) -> Result<PathBuf, Error> {
        let canonical = path.canonicalize().map_err(|e| {
            Error::scene(source, format!("cannot open \"{}\": {e}", path.display()))
        })?;
        if self.roots.iter().any(|root| canonical.starts_with(root)) {
            Ok(canonical)
        } else {
            Err(Error::OutsideScene {
                source_file: source.to_path_buf(),
                path: path.to_path_buf(),
                folder: self.roots[0].clone(),
            })
        }
    }

    /// Reads the file at `path`, which `source` names, after [`Resources::resolve`]:
    /// a regular file of at most `cap` bytes.
    pub(crate) fn read(&self, source: &Path, path: &Path, cap: u64) -> Result<Vec<u8>, Error> {
        self.read_capped(source, path, cap, Cap::Refuse)
    }

    /// Reads the first `length` bytes of the file at `path` as [`Resources::read`] does
    /// (a glTF buffer of `byteLength` bytes may lie in a longer file).
    pub(crate) fn read_prefix(
        &self,
        source: &Path,
        path: &Path,
        length: u64,
    ) -> Result<Vec<u8>, Error> {
        self.read_capped(source, path, length, Cap::Truncate)
    }

    fn read_capped(
        &self,
        source: &Path,
        path: &Path,
        cap: u64,
        mode: Cap,
    ) -> Result<Vec<u8>, Error> {
        let resolved = self.resolve(source, path)?;
        read_file(&resolved, cap, mode).map_err(|e| match e {
            Error::Io { error, .. } => Error::scene(
                source,
                format!("cannot read \"{}\": {error}", path.display()),
            ),
            Error::Scene { message, .. } => {
                Error::scene(source, format!("\"{}\" {message}", path.display()))
            }
            other => other,
        })
    }
}

/// What a read does with a file longer than its cap.
#[derive(Clone, Copy, PartialEq)]
pub(crate) enum Cap {
    /// Refuse the file.
    Refuse,
    /// Read its first `cap` bytes.
    Truncate,
}

/// Reads a regular file of at most `cap` bytes. A FIFO, a device or a folder is refused
/// without blocking: the file is opened non-blocking and checked before any read.
pub(crate) fn read_regular_file(path: &Path, cap: u64) -> Result<Vec<u8>, Error> {
    read_file(path, cap, Cap::Refuse)
}

fn read_file(path: &Path, cap: u64, mode: Cap) -> Result<Vec<u8>, Error> {
    let file = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(path)
        .map_err(|e| Error::io(path, e))?;
    let metadata = file.metadata().map_err(|e| Error::io(path, e))?;
    if !metadata.is_file() {
        return Err(Error::scene(path, "is not a regular file"));
    }
    if metadata.len() > cap && mode == Cap::Refuse {
        return Err(Error::scene(
            path,
            format!(
                "is {}, more than the {} a file of its kind may have",
                human_bytes(metadata.len()),
                human_bytes(cap)
            ),
        ));
    }
    let mut bytes = Vec::new();
    bytes
        .try_reserve_exact(metadata.len().min(cap) as usize)
        .map_err(|_| Error::scene(path, "does not fit in memory"))?;
    // The file may grow while it is read: `take` keeps the cap.
    file.take(cap)
        .read_to_end(&mut bytes)
        .map_err(|e| Error::io(path, e))?;
    Ok(bytes)
}

/// Reads a regular file of at most `cap` bytes as UTF-8 text.
pub(crate) fn read_text_file(path: &Path, cap: u64) -> Result<String, Error> {
    let bytes = read_regular_file(path, cap)?;
    String::from_utf8(bytes).map_err(|e| {
        Error::scene(
            path,
            format!("is not UTF-8 text (byte {})", e.utf8_error().valid_up_to()),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::TempDir;

    #[test]
    fn resources_resolve_inside_the_scene_folder_only() {
        let dir = TempDir::new("resources");
        let scene_dir = dir.path().join("scene");
        std::fs::create_dir(&scene_dir).unwrap();
        std::fs::write(scene_dir.join("inside.bin"), b"ok").unwrap();
        std::fs::write(dir.path().join("outside.bin"), b"secret").unwrap();
        std::os::unix::fs::symlink(dir.path().join("outside.bin"), scene_dir.join("link.bin"))
            .unwrap();
        let source = scene_dir.join("scene.gltf");
        let resources = Resources::for_scene(&source, &LoadOptions::default()).unwrap();
        assert_eq!(
            resources
                .read(&source, &scene_dir.join("inside.bin"), 16)
                .unwrap(),
            b"ok"
        );
        for escape in ["../outside.bin", "link.bin", "./../scene/../outside.bin"] {
            let error = resources
                .read(&source, &scene_dir.join(escape), 16)
                .unwrap_err();
            assert!(
                matches!(error, Error::OutsideScene { .. }),
                "{escape}: {error}"
            );
        }
        let options = LoadOptions {
            allowed_folders: vec![dir.path().to_path_buf()],
            ..LoadOptions::default()
        };
        let wider = Resources::for_scene(&source, &options).unwrap();
        assert_eq!(
            wider
                .read(&source, &scene_dir.join("link.bin"), 16)
                .unwrap(),
            b"secret"
        );
    }

    #[test]
    fn only_regular_files_within_their_cap_are_read() {
        let dir = TempDir::new("regular");
        std::fs::write(dir.path().join("big.bin"), [0u8; 100]).unwrap();
        let error = read_regular_file(&dir.path().join("big.bin"), 99).unwrap_err();
        assert!(error.to_string().contains("more than"), "{error}");
        assert_eq!(
            read_regular_file(&dir.path().join("big.bin"), 100)
                .unwrap()
                .len(),
            100
        );
        let error = read_regular_file(Path::new("/dev/zero"), 1 << 20).unwrap_err();
        assert!(error.to_string().contains("not a regular file"), "{error}");
        let error = read_regular_file(dir.path(), 1 << 20).unwrap_err();
        assert!(
            error.to_string().contains("not a regular file")
                || error.to_string().contains("directory"),
            "{error}"
        );
    }
}
