//! The rays `specula bench --export-rays` writes for another ray tracer, checked against a
//! brute-force trace of the exported triangles.

use std::path::Path;

use glam::Vec3;

use super::{BenchScene, export_rays};
use crate::abi::{GpuRay, GpuRayHit, GpuTriangle};
use crate::cpu::traverse::{Ray, intersect_triangle};
use crate::test_support::{TempDir, load_scene};
use crate::{RenderOptions, prepare};

const DUCK: &str = "tests/data/Duck/Duck.gltf";

/// The nearest triangle `ray` hits below `t_max` among all of them: `(t, index)`.
fn brute_force(triangles: &[GpuTriangle], ray: &Ray, t_max: f32) -> Option<(f32, usize)> {
    let mut nearest = None;
    let mut reach = t_max;
    for (i, tri) in triangles.iter().enumerate() {
        if let Some((t, _, _)) = intersect_triangle(ray, tri, reach) {
            reach = t;
            nearest = Some((t, i));
        }
    }
    nearest
}

fn read<T: bytemuck::Pod>(path: &Path, size: usize) -> Vec<T> {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(bytes.len() % size, 0, "{}", path.display());
    bytemuck::pod_collect_to_vec(&bytes)
}

#[test]
fn exported_rays_and_hits_match_a_brute_force_trace() {
    let dir = TempDir::new("bench-export");
    // As `specula bench --export-rays DIR --width 48 --height 32 --rays 3000` does.
    let mut scene = load_scene(DUCK);
    crate::bench::use_bench_lights(&mut scene);
    let options = RenderOptions {
        width: Some(48),
        height: Some(32),
        cpu_only: true,
        ..RenderOptions::default()
    };
    let prepared = prepare(&scene, &options).unwrap();
    let bounds = scene.bounds();
    let bench = BenchScene::new(DUCK.into(), &prepared, (bounds.min, bounds.max), 3000);
    let scene_dir = dir.path().join("Duck");
    export_rays(&bench, &scene_dir).unwrap();
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(scene_dir.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["schema"], "specula-rays");
    assert_eq!(manifest["version"], 1);

    // The triangles, in scene order, as the loader gives them.
    let expected: Vec<[[f32; 3]; 3]> = scene
        .meshes
        .iter()
        .flat_map(|m| {
            m.indices
                .iter()
                .map(|t| t.map(|i| m.positions[i as usize].to_array()))
        })
        .collect();
    let corners: Vec<[[f32; 3]; 3]> = read(&scene_dir.join("triangles.f32"), 36);
    assert_eq!(corners, expected);
    assert_eq!(manifest["triangles"], corners.len());
    let triangles: Vec<GpuTriangle> = corners
        .iter()
        .map(|&[v0, v1, v2]| GpuTriangle {
            v0,
            v1,
            v2,
            ..GpuTriangle::default()
        })
        .collect();

    for (name, count) in [("primary", 48 * 32), ("shadow", 0), ("random", 3000)] {
        let rays: Vec<GpuRay> = read(&scene_dir.join(format!("{name}.rays")), 32);
        let hits: Vec<GpuRayHit> = read(&scene_dir.join(format!("{name}.hits")), 16);
        let workload = &manifest["workloads"][name];
        assert_eq!(workload["rays"], rays.len(), "{name}");
        assert_eq!(hits.len(), rays.len(), "{name}");
        if count > 0 {
            assert_eq!(rays.len(), count, "{name}");
        }
        let closest = workload["query"] == "closest";
        assert_eq!(closest, name != "shadow");
        let mut hit_count = 0;
        for (ray, hit) in rays.iter().zip(&hits) {
            let r = Ray {
                origin: Vec3::from(ray.origin),
                direction: Vec3::from(ray.direction),
            };
            let found = brute_force(&triangles, &r, ray.t_max);
            assert_eq!(hit.kind != 0, found.is_some(), "{name}: {ray:?} {hit:?}");
            hit_count += usize::from(hit.kind != 0);
            if let (true, Some((t, _))) = (closest, found) {
                // The same distance; the triangle named is hit there (two may tie).
                let tolerance = 1e-4 * t.max(1.0);
                assert!(
                    (hit.t - t).abs() <= tolerance,
                    "{name}: {} against {t}",
                    hit.t
                );
                let named = intersect_triangle(&r, &triangles[hit.index as usize], f32::MAX);
                assert!(
                    named.is_some_and(|(tn, _, _)| (tn - t).abs() <= tolerance),
                    "{name}: triangle {} is not hit at {t}",
                    hit.index
                );
            }
        }
        let rate = workload["hit_rate"].as_f64().unwrap();
        assert!(
            (rate - hit_count as f64 / rays.len() as f64).abs() < 1e-9,
            "{name}"
        );
        // The rays exercise both outcomes.
        assert!(
            hit_count > 0 && hit_count < rays.len(),
            "{name}: {hit_count} hits"
        );
    }
}
