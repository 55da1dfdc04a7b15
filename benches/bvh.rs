//! BVH build per preset, and CPU traversal of camera rays, on the sample meshes.
//! `cargo bench --bench bvh`; figures go to criterion's report, never into tests.

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use specula::bvh::{self, BvhPreset};
use specula::cpu::traverse::{Hit, traverse_closest};
use specula::{RenderOptions, Scene, prepare};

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
            b.iter(|| bvh::build(&tris, preset).expect("build"))
        });
    }
    group.finish();
}

fn cpu_primary(c: &mut Criterion) {
    let scene =
        Scene::load(Path::new("tests/data/FlightHelmet/FlightHelmet.gltf")).expect("sample scene");
    let prepared = prepare(
        &scene,
        &RenderOptions {
            width: Some(256),
            height: Some(256),
            ..RenderOptions::default()
        },
    )
    .expect("prepare");
    c.bench_function("cpu primary rays, FlightHelmet 256x256, one thread", |b| {
        b.iter(|| {
            let mut hits = 0u32;
            for y in 0..256 {
                for x in 0..256 {
                    let ray = specula::cpu::primary_ray(&prepared, x, y, 0.5, 0.5);
                    let mut hit = Hit::none(f32::INFINITY);
                    traverse_closest(&prepared.nodes, &prepared.triangles, &ray, &mut hit);
                    hits += (hit.kind != 0) as u32;
                }
            }
            hits
        })
    });
}

criterion_group!(benches, bvh_build, cpu_primary);
criterion_main!(benches);
