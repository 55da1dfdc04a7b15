//! Traversal throughput on a medium mesh (FlightHelmet, 94k triangles) with the
//! benchmark harness's rays: CPU closest-hit (primary, random) and any-hit (shadow) on
//! all threads as the renderer traces them, each CPU traversal one ray at a time on one
//! thread (the binary tree's scalar walk, the eight-wide tree) to show what packets and
//! the wide tree buy, and the GPU trace kernel (primary) when a Vulkan device is
//! present. `cargo bench --bench traversal`.

use std::path::Path;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::Vec3;
use specula::abi::{HitKind, Query};
use specula::bench::BenchScene;
use specula::cpu::trace_into as cpu_trace_into;
use specula::cpu::traverse::{self, Hit, Ray};
use specula::gpu::{ContextOptions, Renderer};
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
        ("cpu primary", &rays.primary, Query::Closest),
        ("cpu shadow", &rays.shadow, Query::Any),
        ("cpu random", &rays.random, Query::Closest),
    ] {
        group.throughput(Throughput::Elements(list.len() as u64));
        let mut hits = vec![specula::abi::GpuRayHit::default(); list.len()];
        group.bench_function(name, |bench| {
            bench.iter(|| cpu_trace_into(&prepared, list, mode, &mut hits))
        });
    }
    // One thread, one ray at a time, on every so many of the same rays.
    let one_by_one = |list: &[specula::abi::GpuRay], wide: bool| {
        let mut hits = 0u32;
        for r in list.iter().step_by((list.len() >> 16).max(1)) {
            let ray = Ray {
                origin: Vec3::from(r.origin),
                direction: Vec3::from(r.direction),
            };
            let mut hit = Hit::none(r.t_max);
            if wide {
                traverse::closest_triangle(&prepared, &ray, &mut hit);
            } else {
                traverse::traverse_closest(&prepared.nodes, &prepared.triangles, &ray, &mut hit);
            }
            hits += (hit.kind != HitKind::None) as u32;
        }
        hits
    };
    for (name, list) in [("primary", &rays.primary), ("random", &rays.random)] {
        let sampled = list.iter().step_by((list.len() >> 16).max(1)).count();
        group.throughput(Throughput::Elements(sampled as u64));
        for (tree, wide) in [("binary", false), ("eight-wide", true)] {
            group.bench_function(
                format!("cpu {name}, one thread, single rays, {tree}"),
                |b| b.iter(|| one_by_one(list, wide)),
            );
        }
    }
    match Renderer::new(&ContextOptions::default()) {
        Ok(mut gpu) => {
            group.throughput(Throughput::Elements(rays.primary.len() as u64));
            group.bench_function("gpu primary (with upload and read-back)", |bench| {
                bench.iter(|| {
                    gpu.trace(&prepared, &rays.primary, Query::Closest)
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
