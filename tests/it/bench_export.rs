//! `specula bench --export-rays` on the command line: the files written for a scene, and
//! the scenes refused. (src/bench/tests.rs checks the rays and hits against brute force.)

use std::path::Path;
use std::process::Output;

const DUCK: &str = "tests/data/Duck/Duck.gltf";

/// `specula bench --export-rays DIR <args>`, run from the checkout's root.
fn export(dir: &Path, args: &[&str]) -> Output {
    let root = std::env::current_dir().unwrap();
    let mut all = vec!["bench", "--export-rays", dir.to_str().unwrap()];
    all.extend_from_slice(args);
    crate::common::specula_in(&root, &all)
}

#[test]
fn every_file_of_a_scene_is_written() {
    let dir = crate::common::TempDir::new("bench-export-files");
    let out = export(
        dir.path(),
        &["--width", "16", "--height", "8", "--rays", "100", DUCK],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let scene_dir = dir.path().join("Duck");
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(scene_dir.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["schema"], "specula-rays");
    assert_eq!(manifest["workloads"]["primary"]["rays"], 16 * 8);
    assert_eq!(manifest["workloads"]["random"]["rays"], 100);
    for (file, size) in [
        ("triangles.f32", 36),
        ("primary.rays", 32),
        ("primary.hits", 16),
        ("shadow.rays", 32),
        ("shadow.hits", 16),
        ("random.rays", 32),
        ("random.hits", 16),
    ] {
        let bytes = std::fs::read(scene_dir.join(file)).unwrap();
        assert_eq!(bytes.len() % size, 0, "{file}");
    }
}

#[test]
fn two_scenes_bound_for_one_folder_are_refused() {
    let dir = crate::common::TempDir::new("bench-export-twice");
    let out = export(dir.path(), &[DUCK, "tests/data/Duck/../Duck/Duck.gltf"]);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("folder Duck"), "{stderr}");
    assert!(!dir.path().join("Duck").exists(), "nothing is written");
}

#[test]
fn a_scene_with_spheres_or_planes_is_refused() {
    let dir = crate::common::TempDir::new("bench-export-refused");
    let out = crate::common::specula_in(dir.path(), &["bench", "--export-rays", "out", "default"]);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
    assert!(
        stderr.contains("triangles only") && stderr.contains("3 spheres and 1 plane"),
        "{stderr}"
    );
    assert!(
        !dir.path()
            .join("out")
            .join("default")
            .join("triangles.f32")
            .exists()
    );
}
