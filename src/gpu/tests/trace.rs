//! The trace kernel against the CPU traversal on the benchmark's own rays: the same
//! closest primitive for (almost) every ray, the same any-hit answers. The oracle is the
//! CPU backend; the few rays allowed to differ are those that graze an edge, where the
//! two may round a barycentric test differently: at most 0.01% of rays. On lavapipe camera
//! and shadow rays take the kernel's packets, random rays its refilled invocations, and a
//! list of both in turn the packets with their fallback to single rays; on a GPU, one ray
//! an invocation. Every list is then traced in every scheme, whatever the device picks.

use std::path::Path;

use crate::abi::{GpuRay, TRACE_PACKET};
use crate::abi::{Query, TraceScheme, Walk};
use crate::bench::BenchScene;
use crate::cpu::trace as cpu_trace;
use crate::gpu::{ContextOptions, Renderer};
use crate::{PreparedScene, RenderOptions, Scene, prepare};

fn renderer() -> Option<Renderer> {
    crate::test_support::validated_gpu_renderer("the GPU trace test")
}

/// `scene` prepared at `width` × `height`.
fn prepared_at(scene: &Scene, (width, height): (u32, u32)) -> PreparedScene {
    let options = RenderOptions {
        width: Some(width),
        height: Some(height),
        ..RenderOptions::default()
    };
    prepare(scene, &options).unwrap()
}

/// The benchmark's rays through `prepared`: its camera rays, their shadow rays and
/// `random` random rays in `scene`'s bounds.
fn bench_rays<'a>(scene: &Scene, prepared: &'a PreparedScene, random: u32) -> BenchScene<'a> {
    let b = scene.bounds();
    BenchScene::new("scene".into(), prepared, (b.min, b.max), random)
}

fn helmet() -> Scene {
    Scene::load(Path::new("tests/data/FlightHelmet/FlightHelmet.gltf")).unwrap()
}

fn check_scene(renderer: &mut Renderer, name: &str, scene: &Scene) {
    let prepared = prepared_at(scene, (200, 150));
    let rays = bench_rays(scene, &prepared, 20_000);
    // Three packets of camera rays, then one of random rays, and so on: the kernel walks
    // the camera rays in packets and the random ones one by one.
    let size = TRACE_PACKET as usize;
    let mixed: Vec<GpuRay> = (rays.primary.chunks(3 * size))
        .zip(rays.random.chunks(size))
        .flat_map(|(camera, random)| camera.iter().chain(random))
        .copied()
        .collect();
    // Camera rays one short of a whole number of packets: the last packet repeats a ray.
    let short = &rays.primary[..rays.primary.len() - 1];
    // Random rays cut short, each at its own limit up to the scene's size: camera and
    // random rays reach infinity, and a closest hit beyond its ray's limit must not count.
    let b = scene.bounds();
    let size_of_scene = (b.max - b.min).length();
    let limited: Vec<GpuRay> = (rays.random.iter().enumerate())
        .map(|(i, r)| GpuRay {
            t_max: size_of_scene * ((i % 7) as f32 + 0.5) / 7.0,
            ..*r
        })
        .collect();
    // The share of rays the kernel should walk in packets on lavapipe: all camera and
    // shadow rays but those of packets that straddle an octant, three in four of the mixed
    // list; the random rays take refilled invocations.
    for (workload, list, mode, packet_share) in [
        ("primary", &rays.primary[..], Query::Closest, 0.9),
        ("primary short", short, Query::Closest, 0.9),
        ("shadow", &rays.shadow[..], Query::Any, 0.9),
        // Shadow rays end at their light: closest hits within a finite limit.
        ("shadow closest", &rays.shadow[..], Query::Closest, 0.9),
        ("random limited", &limited[..], Query::Closest, 0.0),
        ("random", &rays.random[..], Query::Closest, 0.0),
        ("random any", &rays.random[..], Query::Any, 0.0),
        // Fewer rays than one workgroup's invocations.
        ("random few", &rays.random[..37], Query::Closest, 0.0),
        ("mixed closest", &mixed[..], Query::Closest, 0.7),
        ("mixed any", &mixed[..], Query::Any, 0.7),
    ] {
        let cpu = cpu_trace(&prepared, list, mode);
        let hits = cpu.iter().filter(|h| h.kind != 0).count();
        assert!(
            hits > 0 || mode == Query::Any,
            "{name} {workload}: no ray hits anything"
        );
        // The scheme the device picks, then every scheme whatever the device.
        let (gpu, stats) = renderer.trace(&prepared, list, mode).unwrap();
        let expected = match (renderer.context().info.is_cpu(), packet_share > 0.0) {
            (false, _) => TraceScheme::One,
            (true, true) => TraceScheme::Packets,
            (true, false) => TraceScheme::Refilled,
        };
        assert_eq!(stats.scheme, Some(expected), "{name} {workload}: scheme");
        let mut runs = vec![(gpu, expected)];
        for scheme in [
            TraceScheme::One,
            TraceScheme::Packets,
            TraceScheme::Refilled,
        ] {
            let (gpu, stats) = renderer.trace_in(&prepared, list, mode, scheme).unwrap();
            assert_eq!(stats.scheme, Some(scheme));
            runs.push((gpu, scheme));
        }
        for (gpu, scheme) in runs {
            let what = format!("{name} {workload} ({scheme:?})");
            // Every slot written, by the scheme's walk.
            let walked = |walk: u32| gpu.iter().filter(|h| h.walk == walk).count();
            let in_packets = walked(Walk::Packet.code());
            match scheme {
                TraceScheme::Packets => {
                    assert_eq!(
                        in_packets + walked(Walk::Alone.code()),
                        list.len(),
                        "{what}"
                    );
                    assert!(
                        in_packets as f64 >= packet_share * list.len() as f64,
                        "{what}: {in_packets} of {} rays in packets",
                        list.len()
                    );
                    // The repeated ray's packet is walked too.
                    let last = short.len() - short.len() % size;
                    assert!(
                        workload != "primary short"
                            || gpu[last..].iter().all(|h| h.walk == Walk::Packet.code())
                    );
                }
                TraceScheme::Refilled => {
                    assert_eq!(walked(Walk::Refilled.code()), list.len(), "{what}")
                }
                TraceScheme::One => assert_eq!(walked(Walk::Alone.code()), list.len(), "{what}"),
            }
            assert_eq!(gpu.len(), cpu.len());
            let differing = gpu
                .iter()
                .zip(&cpu)
                .filter(|(g, c)| {
                    // Equal (a miss's infinity), or close; a NaN is neither.
                    let close = g.t == c.t || (g.t - c.t).abs() <= 1e-5 * c.t.abs().max(1.0);
                    g.kind != c.kind || g.index != c.index || !close
                })
                .count();
            eprintln!(
                "{what}: {} rays, {hits} hits, {differing} differ, {in_packets} in packets",
                list.len()
            );
            assert!(
                differing as f64 <= 1e-4 * list.len() as f64,
                "{what}: {differing} of {} rays differ",
                list.len()
            );
        }
    }
    crate::test_support::assert_no_validation_messages(name);
}

#[test]
fn trace_kernel_matches_cpu_traversal() {
    let Some(mut renderer) = renderer() else {
        return;
    };
    let default = crate::scene::builtin::default_scene().unwrap();
    check_scene(&mut renderer, "default", &default);
    check_scene(&mut renderer, "FlightHelmet", &helmet());
}

/// Lists longer than a chunk and a dispatch: the device's limits are lowered so that the
/// rays take several chunks, each bound at its own offset, and each chunk several
/// dispatches, each starting at its own ray. The oracle is the same kernel over the same
/// rays at the device's own limits, in one dispatch: every hit, and the walk that found
/// it, the same.
#[test]
fn lists_in_chunks_and_dispatches_are_traced_as_in_one() {
    let Some(mut whole) = renderer() else {
        return;
    };
    let limited = |storage, groups| {
        let options = ContextOptions {
            validation: true,
            storage_buffer_limit: Some(storage),
            dispatch_group_limit: Some(groups),
            ..ContextOptions::default()
        };
        crate::test_support::gpu_renderer(&options, "the GPU trace test").expect("a device")
    };
    // 64 KiB holds 2048 rays a chunk and 1 MiB 32768. Two workgroups of 64 invocations
    // cover 128 rays a dispatch one ray each, 512 in packets and 8192 refilled.
    let mut slices = [limited(64 << 10, 2), limited(1 << 20, 2)];
    let helmet = helmet();
    let prepared = prepared_at(&helmet, (256, 160));
    let rays = bench_rays(&helmet, &prepared, 40_000);
    for (workload, list, mode) in [
        ("primary", &rays.primary[..], Query::Closest),
        ("shadow", &rays.shadow[..], Query::Any),
        ("random", &rays.random[..], Query::Closest),
        ("random any", &rays.random[..], Query::Any),
    ] {
        // Shadow rays leave only from the camera rays' hits; the others fill two chunks
        // of 32768.
        let least = if mode == Query::Any && workload == "shadow" {
            2 * 2048
        } else {
            32768
        };
        assert!(list.len() > least, "{workload}: {} rays", list.len());
        for scheme in [
            TraceScheme::One,
            TraceScheme::Packets,
            TraceScheme::Refilled,
        ] {
            let (expected, _) = whole.trace_in(&prepared, list, mode, scheme).unwrap();
            for (i, renderer) in slices.iter_mut().enumerate() {
                let (hits, _) = renderer.trace_in(&prepared, list, mode, scheme).unwrap();
                let what = format!("{workload} ({scheme:?}, limits {i})");
                assert_eq!(hits.len(), expected.len(), "{what}");
                let differing = hits
                    .iter()
                    .zip(&expected)
                    .position(|(h, e)| bytemuck::bytes_of(h) != bytemuck::bytes_of(e));
                assert_eq!(differing, None, "{what}: first differing ray");
            }
        }
    }
    crate::test_support::assert_no_validation_messages("lists in chunks and dispatches");
}

/// A scene kept on the device through batch after batch of rays, of both queries and
/// every scheme, finds what one-shot traces (which upload the scene each time) find, bit
/// for bit, with the upload in place and through a staging buffer.
#[test]
fn a_resident_scene_traces_batch_after_batch_as_one_shot_traces_do() {
    let Some(mut one_shot) = renderer() else {
        return;
    };
    let helmet = helmet();
    let prepared = prepared_at(&helmet, (160, 120));
    let rays = bench_rays(&helmet, &prepared, 5000);
    // Short and long batches in turn, so that each trace's buffers differ in size from
    // the last one's.
    let batches = [
        (&rays.primary[..1000], Query::Closest, TraceScheme::Packets),
        (&rays.random[..37], Query::Closest, TraceScheme::Refilled),
        (&rays.shadow[..], Query::Any, TraceScheme::Packets),
        (&rays.primary[..], Query::Closest, TraceScheme::One),
        (&rays.random[..], Query::Any, TraceScheme::Refilled),
        (&rays.random[..], Query::Closest, TraceScheme::One),
    ];
    let expected: Vec<_> = batches
        .iter()
        .map(|&(list, mode, scheme)| one_shot.trace_in(&prepared, list, mode, scheme).unwrap().0)
        .collect();
    assert!(
        expected[3].iter().any(|h| h.kind != 0),
        "no camera ray hits"
    );
    let staged = ContextOptions {
        validation: true,
        staged_upload: true,
        ..ContextOptions::default()
    };
    let mut staged =
        crate::test_support::gpu_renderer(&staged, "the GPU trace test").expect("a device");
    for (renderer, upload) in [(&mut one_shot, "in place"), (&mut staged, "staged")] {
        let mut resident = renderer.resident(&prepared).unwrap();
        for (i, &(list, mode, scheme)) in batches.iter().enumerate() {
            let (hits, stats) = resident.trace_in(list, mode, scheme).unwrap();
            assert_eq!(stats.scheme, Some(scheme));
            assert!(
                hits == expected[i],
                "{upload}: batch {i} differs from its one-shot trace"
            );
        }
        let (hits, _) = resident.trace(&rays.primary, Query::Closest).unwrap();
        assert!(
            hits.iter()
                .zip(&expected[3])
                .all(|(h, e)| (h.t, h.kind, h.index) == (e.t, e.kind, e.index))
        );
    }
    // The renderer is free again once the resident scene is dropped.
    one_shot.render(&prepared).unwrap();
    crate::test_support::assert_no_validation_messages("a resident scene");
}
