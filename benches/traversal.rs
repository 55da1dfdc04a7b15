//! Traversal throughput on a medium mesh (FlightHelmet, 94k triangles) with the
//! benchmark harness's rays, through the backend interface: the CPU backend's closest
//! hits (primary, random) and any hits (shadow) on all threads as the renderer traces
//! them, and the same on the GPU backend (upload and read-back included) when a Vulkan
//! device is present. `cargo bench --bench traversal`.

use std::path::Path;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use specula::bench::BenchScene;
use specula::gpu::ContextOptions;
use specula::{Backend, Engine, GpuRayHit, Query, RenderOptions, Scene, prepare};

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

    let mut engines = vec![("cpu", Engine::new(Backend::Cpu, &ContextOptions::default()))];
    engines.push(("gpu", Engine::new(Backend::Gpu, &ContextOptions::default())));
    let mut group = c.benchmark_group("FlightHelmet 512x512");
    group.sample_size(10);
    for (backend, engine) in &mut engines {
        let engine = match engine {
            Ok(engine) => engine,
            Err(e) => {
                eprintln!("skipping the {backend} bench: {e}");
                continue;
            }
        };
        for (workload, list, query) in [
            ("primary", &rays.primary, Query::Closest),
            ("shadow", &rays.shadow, Query::Any),
            ("random", &rays.random, Query::Closest),
        ] {
            group.throughput(Throughput::Elements(list.len() as u64));
            let mut hits = vec![GpuRayHit::default(); list.len()];
            group.bench_function(format!("{backend} {workload}"), |bench| {
                bench.iter(|| {
                    engine
                        .trace_into(&prepared, list, query, &mut hits)
                        .expect("trace")
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, traversal);
criterion_main!(benches);
