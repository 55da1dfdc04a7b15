//! The trace kernel against the CPU traversal on the benchmark's own rays: the same
//! closest primitive for (almost) every ray, the same any-hit answers. The oracle is the
//! CPU backend; the few rays allowed to differ are those that graze an edge, where the
//! two may round a barycentric test differently: at most 0.01% of rays. Camera and shadow
//! rays take the kernel's packets, random rays its one ray per invocation, and a list of
//! both in turn the packets with their fallback to single rays.

mod common;

use std::path::Path;

use specula::bench::{BenchScene, cpu_trace};
use specula::gpu::Renderer;
use specula::layout::{GpuRay, TRACE_ANY, TRACE_CLOSEST, TRACE_PACKET};
use specula::{RenderOptions, Scene, prepare};

fn renderer() -> Option<Renderer> {
    common::validated_gpu_renderer("the GPU trace test")
}

fn check_scene(renderer: &mut Renderer, name: &str, scene: &Scene) {
    let prepared = prepare(
        scene,
        &RenderOptions {
            width: Some(200),
            height: Some(150),
            ..RenderOptions::default()
        },
    )
    .unwrap();
    let b = scene.bounds();
    let rays = BenchScene::new(name.to_string(), &prepared, (b.min, b.max), 20_000);
    // Three packets of camera rays, then one of random rays, and so on, one ray short of a
    // whole packet at the end: the kernel walks them in packets, the random ones one by
    // one.
    let size = TRACE_PACKET as usize;
    let mixed: Vec<GpuRay> = (rays.primary.chunks(3 * size))
        .zip(rays.random.chunks(size))
        .flat_map(|(camera, random)| camera.iter().chain(random))
        .copied()
        .collect();
    let mixed = &mixed[..mixed.len() - 1];
    for (workload, list, mode, packets) in [
        ("primary", &rays.primary[..], TRACE_CLOSEST, true),
        ("shadow", &rays.shadow[..], TRACE_ANY, true),
        ("random", &rays.random[..], TRACE_CLOSEST, false),
        ("mixed closest", mixed, TRACE_CLOSEST, true),
        ("mixed any", mixed, TRACE_ANY, true),
    ] {
        let (gpu, stats) = renderer.trace(&prepared, list, mode).unwrap();
        assert_eq!(stats.packets, packets, "{name} {workload}: packets");
        let cpu = cpu_trace(&prepared, list, mode);
        assert_eq!(gpu.len(), cpu.len());
        let differing = gpu
            .iter()
            .zip(&cpu)
            .filter(|(g, c)| {
                g.kind != c.kind
                    || g.index != c.index
                    || (g.t - c.t).abs() > 1e-5 * c.t.abs().max(1.0)
            })
            .count();
        let hits = cpu.iter().filter(|h| h.kind != 0).count();
        eprintln!(
            "{name} {workload}: {} rays, {hits} hits, {differing} differ",
            list.len()
        );
        assert!(
            hits > 0 || mode == TRACE_ANY,
            "{name} {workload}: no ray hits anything"
        );
        assert!(
            differing as f64 <= 1e-4 * list.len() as f64,
            "{name} {workload}: {differing} of {} rays differ",
            list.len()
        );
    }
    common::assert_no_validation_messages(name);
}

#[test]
fn trace_kernel_matches_cpu_traversal() {
    let Some(mut renderer) = renderer() else {
        return;
    };
    let default = specula::scene::builtin::default_scene().unwrap();
    check_scene(&mut renderer, "default", &default);
    let helmet = Scene::load(Path::new("tests/data/FlightHelmet/FlightHelmet.gltf")).unwrap();
    check_scene(&mut renderer, "FlightHelmet", &helmet);
}
