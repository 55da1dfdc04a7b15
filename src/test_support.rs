//! What the unit tests share: a GPU renderer or a loud skip where there is no Vulkan
//! device (under CI, where lavapipe is installed, a missing device is a failure), the
//! validation layer's verdict; scenes, temporary folders and deterministic random
//! numbers.

use std::path::{Path, PathBuf};

use glam::Vec3;

use crate::Scene;
use crate::gpu::{ContextOptions, Renderer};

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

/// [`gpu_renderer`] with the Khronos validation layer enabled where it is installed.
pub fn validated_gpu_renderer(what: &str) -> Option<Renderer> {
    let options = ContextOptions {
        validation: true,
        ..ContextOptions::default()
    };
    gpu_renderer(&options, what)
}

/// Fails with the validation layer's messages, if it sent any since the last call;
/// `context` (a scene or case) heads the failure.
pub fn assert_no_validation_messages(context: &str) {
    let messages = crate::gpu::take_validation_messages();
    assert!(
        messages.is_empty(),
        "{context}: validation messages:\n{}",
        messages.join("\n")
    );
}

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
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// The scene at `path` (glTF or TOML, by extension).
pub fn load_scene(path: &str) -> Scene {
    Scene::load(Path::new(path)).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// A TOML scene given as text, its files looked up in `tests/data`.
pub fn toml_scene(text: &str) -> Scene {
    crate::scene::toml::parse(text, Path::new("test.toml"), Path::new("tests/data"))
        .unwrap_or_else(|e| panic!("{e}"))
}

/// Knuth's MMIX linear congruential generator: deterministic, no dependency.
pub struct Lcg(pub u64);

impl Lcg {
    pub fn next_u32(&mut self) -> u32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 32) as u32
    }

    /// Uniform in `[0, 1)`.
    pub fn unit(&mut self) -> f32 {
        (self.next_u32() >> 8) as f32 / 16_777_216.0
    }

    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.unit()
    }

    pub fn point(&mut self, lo: f32, hi: f32) -> Vec3 {
        Vec3::new(self.range(lo, hi), self.range(lo, hi), self.range(lo, hi))
    }

    /// A unit vector, uniform on the sphere (by rejection).
    pub fn direction(&mut self) -> Vec3 {
        loop {
            let v = self.point(-1.0, 1.0);
            let l = v.length_squared();
            if l > 1e-4 && l <= 1.0 {
                return v / l.sqrt();
            }
        }
    }
}

/// `count` random triangles of edge up to about 2 in the cube `[-10, 10]³`, some of them
/// long slivers, so that boxes overlap and the builders have work to do.
pub fn random_triangles(rng: &mut Lcg, count: usize) -> Vec<[Vec3; 3]> {
    let mut triangles = Vec::with_capacity(count);
    while triangles.len() < count {
        let a = rng.point(-10.0, 10.0);
        let size = if rng.unit() < 0.1 { 6.0 } else { 1.0 };
        let b = a + rng.point(-size, size);
        let c = a + rng.point(-1.0, 1.0);
        if (b - a).cross(c - a).length() > 1e-3 {
            triangles.push([a, b, c]);
        }
    }
    triangles
}
