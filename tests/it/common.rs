//! Helpers shared by the integration tests: folders under the system temp dir, runs of
//! the `specula` binary, scene loading that panics with the loader's message, and a GPU
//! renderer or a loud skip where there is no Vulkan device (under CI, where lavapipe is
//! installed, a missing device is a failure).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use specula::Scene;
use specula::gpu::{ContextOptions, Renderer};

/// This test process's folder `name` under the system temp dir.
fn temp_path(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("specula-{name}-{}", std::process::id()))
}

/// A folder of this test process's own under the system temp dir, created if it is not
/// there yet and left behind afterwards, so that tests can share it.
pub fn scratch_dir(name: &str) -> PathBuf {
    let dir = temp_path(name);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A fresh, empty folder under the system temp dir, removed on drop.
pub struct TempDir(PathBuf);

impl TempDir {
    /// The folder `name`, emptied first if an earlier run left it behind.
    pub fn new(name: &str) -> TempDir {
        let path = temp_path(name);
        let _ = std::fs::remove_dir_all(&path);
        std::fs::create_dir_all(&path).expect("create temp dir");
        TempDir(path)
    }

    /// Where the folder is.
    pub fn path(&self) -> &Path {
        &self.0
    }

    /// Writes the file `name` in the folder.
    pub fn write(&self, name: &str, contents: impl AsRef<[u8]>) {
        std::fs::write(self.0.join(name), contents).expect("write file");
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// The `specula` binary under test, for a run that needs more than [`specula_in`] gives.
pub fn specula_command() -> Command {
    Command::new(env!("CARGO_BIN_EXE_specula"))
}

/// Runs `specula <args>` in `dir` to the end and returns its exit status and output.
pub fn specula_in(dir: &Path, args: &[&str]) -> Output {
    specula_command()
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run specula")
}

/// Longest a run of [`run_limited`] may take.
pub const RUN_LIMIT: std::time::Duration = std::time::Duration::from_secs(5);

/// Runs `command` in `dir` with no input and stdout discarded, under [`RUN_LIMIT`]: its
/// status and stderr. A run past the limit is killed and fails the test.
pub fn run_limited(dir: &Path, mut command: Command) -> (std::process::ExitStatus, String) {
    use std::process::Stdio;
    let what = format!("{command:?}");
    let mut child = command
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run the command");
    let start = std::time::Instant::now();
    loop {
        if let Some(status) = child.try_wait().expect("wait") {
            let mut stderr = String::new();
            use std::io::Read;
            child
                .stderr
                .take()
                .unwrap()
                .read_to_string(&mut stderr)
                .unwrap();
            return (status, stderr);
        }
        if start.elapsed() > RUN_LIMIT {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{what}: still running after {RUN_LIMIT:?}");
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
}

/// The scene at `path` (glTF or TOML, by extension).
pub fn load_scene(path: &str) -> Scene {
    Scene::load(Path::new(path)).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// A TOML scene given as text, its files looked up in `tests/data`.
pub fn toml_scene(text: &str) -> Scene {
    specula::scene::toml::parse(text, Path::new("test.toml"), Path::new("tests/data"))
        .unwrap_or_else(|e| panic!("{e}"))
}

/// A renderer, or `None` after a loud skip message where there is no Vulkan device;
/// under CI a missing device fails the test. `what` names the tests for the message.
pub fn gpu_renderer(options: &ContextOptions, what: &str) -> Option<Renderer> {
    match Renderer::new(options) {
        Ok(r) => Some(r),
        Err(e) if std::env::var_os("CI").is_none() => {
            eprintln!("\n*** SKIPPED: no Vulkan device, {what} not run: {e} ***\n");
            None
        }
        Err(e) => panic!("CI needs a Vulkan device (lavapipe) for {what}: {e}"),
    }
}

/// The CPU backend's render of `prepared`, through the backend interface.
pub fn cpu_render(
    prepared: &specula::PreparedScene,
    progress: &(dyn Fn(u64) + Sync),
) -> (specula::Image, specula::RenderStats) {
    let mut engine = specula::Engine::Cpu { fallback: None };
    engine
        .render(prepared, progress)
        .expect("the CPU backend renders")
}
