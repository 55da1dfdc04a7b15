//! BVH build per preset on the million-triangle sample scene, the binary tree alone and
//! with the GPU's wide tree.
//! `cargo bench --bench bvh`; figures go to criterion's report, never into tests.

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use specula::Scene;
use specula::bvh::{self, BvhPreset};

fn triangles(scene: &Scene) -> Vec<[glam::Vec3; 3]> {
    scene
        .meshes
        .iter()
        .flat_map(|m| m.indices.iter().map(|t| t.map(|i| m.positions[i as usize])))
        .collect()
}

fn bvh_build(c: &mut Criterion) {
    let scene = Scene::load(Path::new(
        "tests/data/MetalRoughSpheresNoTextures/MetalRoughSpheresNoTextures.gltf",
    ))
    .expect("sample scene");
    let tris = triangles(&scene);
    let mut group = c.benchmark_group("bvh build, 1M triangles");
    group.sample_size(10);
    for preset in BvhPreset::ALL {
        group.bench_function(preset.name(), |b| {
            b.iter(|| bvh::build(&tris, preset, false).expect("build"))
        });
        group.bench_function(format!("{} with the GPU's wide tree", preset.name()), |b| {
            b.iter(|| bvh::build(&tris, preset, true).expect("build"))
        });
    }
    group.finish();
}

criterion_group!(benches, bvh_build);
criterion_main!(benches);
