//! Traversal throughput on a medium mesh (FlightHelmet, 94k triangles) with the
//! benchmark harness's rays: CPU closest-hit (primary, random) and any-hit (shadow) on
//! all threads, and the GPU trace kernel (primary) when a Vulkan device is present.
//! `cargo bench --bench traversal`.

use std::path::Path;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use specula::bench::{BenchScene, cpu_trace};
use specula::gpu::{ContextOptions, Renderer};
use specula::layout::{TRACE_ANY, TRACE_CLOSEST};
use specula::{RenderOptions, Scene, prepare};

fn traversal(c: &mut Criterion) {
    let scene =
        Scene::load(Path::new("tests/data/FlightHelmet/FlightHelmet.gltf")).expect("sample scene");
    let prepared = prepare(
        &scene,
        &RenderOptions {
            width: Some(512),
            height: Some(512),
            ..RenderOptions::default()
        },
    )
    .expect("prepare");
    let b = scene.bounds();
    let rays = BenchScene::new("FlightHelmet".into(), &prepared, (b.min, b.max), 1 << 18);

    let mut group = c.benchmark_group("FlightHelmet 512x512");
    group.sample_size(10);
    for (name, list, mode) in [
        ("cpu primary", &rays.primary, TRACE_CLOSEST),
        ("cpu shadow", &rays.shadow, TRACE_ANY),
        ("cpu random", &rays.random, TRACE_CLOSEST),
    ] {
        group.throughput(Throughput::Elements(list.len() as u64));
        group.bench_function(name, |bench| {
            bench.iter(|| cpu_trace(&prepared, list, mode))
        });
    }
    match Renderer::new(&ContextOptions::default()) {
        Ok(mut gpu) => {
            group.throughput(Throughput::Elements(rays.primary.len() as u64));
            group.bench_function("gpu primary (with upload and read-back)", |bench| {
                bench.iter(|| {
                    gpu.trace(&prepared, &rays.primary, TRACE_CLOSEST)
                        .expect("trace")
                })
            });
        }
        Err(e) => eprintln!("skipping the GPU bench: {e}"),
    }
    group.finish();
}

criterion_group!(benches, traversal);
criterion_main!(benches);
