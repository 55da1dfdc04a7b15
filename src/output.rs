//! Files written whole or not at all, and nothing left behind.
//!
//! An output appears under its name only once complete: it is written to a temporary
//! file in the same folder and renamed over the name, so that a reader sees the old file
//! or the new one, and a symbolic link at the name is replaced, never written through.
//!
//! On Linux the temporary file has no name while it is written (`O_TMPFILE`): if the
//! process dies, even by SIGKILL, the kernel frees it. It gets a name just before the
//! rename (`linkat` through `/proc/self/fd`). Elsewhere, or on a filesystem without
//! `O_TMPFILE`, it is created under an unpredictable name, exclusively (`O_EXCL`), as
//! `.NAME.specula-XXXXXX.tmp`.
//!
//! A named temporary file is removed when its write fails, and on SIGINT or SIGTERM once
//! [`clean_up_on_signals`] has run. One left by a process killed outright is removed by
//! the next write of the same output: a writer holds an advisory lock (`flock`) on its
//! temporary file, which the kernel drops when the writer dies, so that a file of this
//! pattern that can be locked belongs to no live writer.

use std::ffi::{OsStr, OsString};
use std::fs::{File, Permissions};
use std::io::{self, Write};
use std::os::unix::ffi::OsStrExt;
use std::os::unix::fs::{OpenOptionsExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Mutex, MutexGuard, PoisonError};

use tempfile::NamedTempFile;

use crate::error::Error;

/// Between the output's name and the random part of a temporary file's name.
const TEMPORARY_MARK: &str = ".specula-";
/// The end of a temporary file's name.
const TEMPORARY_SUFFIX: &str = ".tmp";
/// Random letters and digits in a temporary file's name.
const RANDOM_CHARS: usize = 6;

/// The temporary files that have a name now: what SIGINT and SIGTERM remove.
static NAMED_TEMPORARIES: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// The registry, whatever a thread that panicked while holding it left: a list of paths
/// is valid at every step.
fn named_temporaries() -> MutexGuard<'static, Vec<PathBuf>> {
    NAMED_TEMPORARIES
        .lock()
        .unwrap_or_else(PoisonError::into_inner)
}

/// Writes `bytes` to `path` as the module says: the file appears under `path` only once
/// complete and synced, replacing what was there (a symbolic link included, not its
/// target). Errors name `path`, not the temporary file.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    let name = path
        .file_name()
        .ok_or_else(|| Error::scene(path, "not a file name"))?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    remove_leftovers(dir, name);
    let prefix = temporary_prefix(name);
    let mut names = tempfile::Builder::new();
    names
        .prefix(&prefix)
        .suffix(TEMPORARY_SUFFIX)
        .rand_bytes(RANDOM_CHARS)
        // As `File::create` makes them: the umask decides.
        .permissions(Permissions::from_mode(0o666));

    #[cfg(target_os = "linux")]
    if let Some(result) = write_unnamed(&names, dir, path, bytes) {
        return result;
    }
    write_named(&names, dir, path, bytes)
}

/// The start of the names of `name`'s temporary files: `.NAME.specula-`.
fn temporary_prefix(name: &OsStr) -> OsString {
    let mut prefix = OsString::from(".");
    prefix.push(name);
    prefix.push(TEMPORARY_MARK);
    prefix
}

/// Whether `file_name` is exactly the name of one of `name`'s temporary files.
fn is_temporary_of(file_name: &OsStr, name: &OsStr) -> bool {
    let prefix = temporary_prefix(name);
    file_name
        .as_bytes()
        .strip_prefix(prefix.as_bytes())
        .and_then(|rest| rest.strip_suffix(TEMPORARY_SUFFIX.as_bytes()))
        .is_some_and(|random| {
            random.len() == RANDOM_CHARS && random.iter().all(u8::is_ascii_alphanumeric)
        })
}

/// Removes the temporary files of `name` in `dir` that no live writer holds: regular files
/// whose name is exactly the pattern, opened without following a symbolic link and
/// without blocking on a FIFO. Failures are ignored: a leftover is not worth refusing the
/// write for.
fn remove_leftovers(dir: &Path, name: &OsStr) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        if !is_temporary_of(&entry.file_name(), name) {
            continue;
        }
        let candidate = entry.path();
        let Ok(file) = std::fs::OpenOptions::new()
            .read(true)
            .custom_flags(libc::O_NOFOLLOW | libc::O_NONBLOCK)
            .open(&candidate)
        else {
            continue;
        };
        let regular = file.metadata().is_ok_and(|m| m.is_file());
        if regular && file.try_lock().is_ok() {
            let _ = std::fs::remove_file(&candidate);
        }
    }
}

/// Writes `bytes` into an unnamed file in `dir`, names it and renames it over `path`.
/// `None` where the filesystem has no `O_TMPFILE` or `/proc` is not mounted: the caller
/// writes a named file instead.
#[cfg(target_os = "linux")]
fn write_unnamed(
    names: &tempfile::Builder,
    dir: &Path,
    path: &Path,
    bytes: &[u8],
) -> Option<Result<(), Error>> {
    use rustix::fs::{AtFlags, CWD, Mode, OFlags};
    use std::os::fd::AsRawFd;

    let flags = OFlags::TMPFILE | OFlags::WRONLY | OFlags::CLOEXEC;
    let mut file = File::from(rustix::fs::open(dir, flags, Mode::from_raw_mode(0o666)).ok()?);
    // Held until the file is renamed, so that no other writer's clean-up takes the name
    // it has for a moment. (Where there are no locks, there is no such clean-up either.)
    let _ = file.try_lock();
    if let Err(e) = fill(&mut file, bytes) {
        return Some(Err(Error::io(path, e)));
    }
    let proc_path = format!("/proc/self/fd/{}", file.as_raw_fd());
    let linked = create_registered(|| {
        names.make_in(dir, |temporary| {
            rustix::fs::linkat(CWD, &proc_path, CWD, temporary, AtFlags::SYMLINK_FOLLOW)
                .map_err(io::Error::from)
        })
    })
    .ok()?;
    Some(rename_into_place(linked, path))
}

/// Writes `bytes` into a new file of an unpredictable name in `dir` and renames it over
/// `path`; the file is removed if anything fails.
fn write_named(
    names: &tempfile::Builder,
    dir: &Path,
    path: &Path,
    bytes: &[u8],
) -> Result<(), Error> {
    let mut temporary =
        create_registered(|| names.tempfile_in(dir)).map_err(|e| Error::io(path, e))?;
    // A new file: only a clean-up that opened it in the instant since can hold it.
    let _ = temporary.as_file().try_lock();
    if let Err(e) = fill(temporary.as_file_mut(), bytes) {
        let name = temporary.path().to_path_buf();
        drop(temporary);
        deregister(&name);
        return Err(Error::io(path, e));
    }
    rename_into_place(temporary, path)
}

/// Writes all of `bytes` and waits for them to reach the disk.
fn fill(file: &mut File, bytes: &[u8]) -> io::Result<()> {
    file.write_all(bytes)?;
    file.sync_all()
}

/// Creates a named temporary file with `create` and registers its name, both under the
/// registry's lock, so that a signal handler sees either no file or a registered one.
fn create_registered<T>(
    create: impl FnOnce() -> io::Result<NamedTempFile<T>>,
) -> io::Result<NamedTempFile<T>> {
    let mut registry = named_temporaries();
    let temporary = create()?;
    registry.push(temporary.path().to_path_buf());
    Ok(temporary)
}

fn deregister(temporary: &Path) {
    named_temporaries().retain(|p| p != temporary);
}

/// Renames `temporary` over `path` (or removes it when that fails), then forgets its
/// name: a signal in between finds nothing left to remove.
fn rename_into_place<T>(temporary: NamedTempFile<T>, path: &Path) -> Result<(), Error> {
    let name = temporary.path().to_path_buf();
    let result = temporary.persist(path).map(drop).map_err(|e| e.error);
    deregister(&name);
    result.map_err(|e| Error::io(path, e))
}

/// Installs, once per process, what keeps signals from leaving temporary files behind:
/// a thread that on SIGINT or SIGTERM removes the named temporary files being written
/// and exits with status 128 + the signal's number, and a handler for SIGXFSZ, so that a
/// write past the file size limit (`ulimit -f`) fails with `EFBIG` and is reported
/// instead of killing the process. For programs, not libraries: it takes these signals
/// over for the whole process.
pub fn clean_up_on_signals() -> io::Result<()> {
    use signal_hook::consts::{SIGINT, SIGTERM, SIGXFSZ};

    static INSTALLED: AtomicBool = AtomicBool::new(false);
    if INSTALLED.swap(true, Ordering::SeqCst) {
        return Ok(());
    }
    let install = || {
        let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGXFSZ])?;
        std::thread::Builder::new()
            .name("specula-signals".into())
            .spawn(move || {
                for signal in signals.forever() {
                    // The write that went past the limit fails with EFBIG and cleans up
                    // after itself.
                    if signal == SIGXFSZ {
                        continue;
                    }
                    // Held until the exit, so that no new temporary file appears.
                    let registry = named_temporaries();
                    for temporary in registry.iter() {
                        let _ = std::fs::remove_file(temporary);
                    }
                    std::process::exit(128 + signal);
                }
            })
            .map(drop)
    };
    install().inspect_err(|_| INSTALLED.store(false, Ordering::SeqCst))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_the_exact_pattern_is_a_temporary_file() {
        let name = OsStr::new("o.png");
        assert!(is_temporary_of(
            OsStr::new(".o.png.specula-aZ09xy.tmp"),
            name
        ));
        for other in [
            ".o.png.specula-aZ09x.tmp",
            ".o.png.specula-aZ09xyz.tmp",
            ".o.png.specula-aZ-9xy.tmp",
            ".o.png.specula-aZ09xy.tmp~",
            "o.png.specula-aZ09xy.tmp",
            ".o.png.x.specula-aZ09xy.tmp",
            ".o.png.1234.tmp",
        ] {
            assert!(!is_temporary_of(OsStr::new(other), name), "{other}");
        }
        // Another output whose name starts like this one's.
        assert!(!is_temporary_of(
            OsStr::new(".o.png.x.specula-aZ09xy.tmp"),
            OsStr::new("o.png")
        ));
    }

    #[test]
    fn the_named_fallback_writes_the_file_and_leaves_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("o.bin");
        let mut names = tempfile::Builder::new();
        let prefix = temporary_prefix(OsStr::new("o.bin"));
        names
            .prefix(&prefix)
            .suffix(TEMPORARY_SUFFIX)
            .rand_bytes(RANDOM_CHARS);
        write_named(&names, dir.path(), &path, b"first").unwrap();
        write_named(&names, dir.path(), &path, b"second").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"second");
        let entries: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(entries, [OsString::from("o.bin")]);
        // Other tests write at the same time: only this folder's names must be gone.
        assert!(
            !named_temporaries()
                .iter()
                .any(|p| p.starts_with(dir.path()))
        );
    }

    #[test]
    fn a_leftover_held_by_a_live_writer_stays() {
        let dir = tempfile::tempdir().unwrap();
        let leftover = dir.path().join(".o.bin.specula-Abc123.tmp");
        let held = dir.path().join(".o.bin.specula-Held00.tmp");
        std::fs::write(&leftover, b"dead").unwrap();
        std::fs::write(&held, b"alive").unwrap();
        let lock = File::open(&held).unwrap();
        lock.try_lock().unwrap();
        write_atomically(&dir.path().join("o.bin"), b"new").unwrap();
        assert!(!leftover.exists());
        assert!(held.exists());
    }
}
