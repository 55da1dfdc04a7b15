//! A scene's preparation per BVH preset on the million-triangle sample scene: the CPU's
//! trees (the binary tree and its eight-wide collapse), and the GPU's (the binary tree and
//! the compressed wide tree). `cargo bench --bench bvh`; figures go to criterion's report,
//! never into tests.

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use specula::{BvhPreset, RenderOptions, Scene, prepare};

fn bvh_build(c: &mut Criterion) {
    let scene = Scene::load(Path::new(
        "tests/data/MetalRoughSpheresNoTextures/MetalRoughSpheresNoTextures.gltf",
    ))
    .expect("sample scene");
    let mut group = c.benchmark_group("prepare, 1M triangles");
    group.sample_size(10);
    for preset in BvhPreset::ALL {
        for (trees, cpu_only) in [("the CPU's trees", true), ("the GPU's trees", false)] {
            let options = RenderOptions {
                width: Some(64),
                height: Some(64),
                bvh_preset: preset,
                cpu_only,
                gpu_only: !cpu_only,
                ..RenderOptions::default()
            };
            group.bench_function(format!("{}, {trees}", preset.name()), |b| {
                b.iter(|| prepare(&scene, &options).expect("prepare"))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bvh_build);
criterion_main!(benches);
