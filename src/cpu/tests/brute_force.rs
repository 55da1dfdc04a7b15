//! The BVH traversals against a loop over every triangle.
//!
//! Oracle: `intersect_triangle` applied to every triangle of the scene, in scene order,
//! keeping the smallest `t`. The BVH must find the same triangle at the same `t`
//! (bit-identical: both run the same test on the same vertices; a tie between two
//! triangles at exactly the same `t` may pick either), and `traverse_any` must say "hit"
//! exactly when the loop finds a `t` in `(0, t_max)`. The packet traversals are held to
//! the same oracle, lane by lane, on packets of random and of coherent rays, and so is
//! the eight-wide BVH collapsed from the binary one. The SIMD traversals run on the best
//! instruction set the processor has; on the others (the SSE2 baseline where AVX2 is
//! there) they must find the same hits bit for bit.

use std::path::Path;

use crate::abi::GpuTriangle;
use crate::abi::HitKind;
use crate::bvh::BvhPreset;
use crate::bvh::MAX_BVH_DEPTH;
use crate::cpu::packet::LANES;
use crate::cpu::simd::{Level, levels};
use crate::cpu::traverse::{Hit, Ray, intersect_triangle, traverse_any, traverse_closest};
use crate::cpu::{binary, bvh8};
use crate::scene::{Mesh, Scene};
use crate::test_support::{Lcg, random_triangles};
use crate::{PreparedScene, RenderOptions};
use glam::Vec3;

fn scene_of(triangles: &[[Vec3; 3]]) -> Scene {
    let positions: Vec<Vec3> = triangles.iter().flatten().copied().collect();
    let indices: Vec<[u32; 3]> = (0..triangles.len() as u32)
        .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
        .collect();
    let normals = crate::scene::vertex_normals(&positions, &indices);
    Scene {
        meshes: vec![Mesh {
            positions,
            normals,
            indices,
            ..Mesh::default()
        }],
        ..Scene::default()
    }
}

fn prepare(scene: &Scene, preset: BvhPreset) -> PreparedScene {
    crate::prepare(
        scene,
        &RenderOptions {
            width: Some(1),
            height: Some(1),
            bvh_preset: preset,
            ..RenderOptions::default()
        },
    )
    .expect("prepare")
}

/// The scene's triangles in scene order, as the ray test reads them.
fn scene_triangles(scene: &Scene) -> Vec<GpuTriangle> {
    scene
        .meshes
        .iter()
        .flat_map(|mesh| {
            mesh.indices.iter().map(|tri| {
                let [v0, v1, v2] = tri.map(|i| mesh.positions[i as usize].to_array());
                GpuTriangle {
                    v0,
                    v1,
                    v2,
                    ..GpuTriangle::default()
                }
            })
        })
        .collect()
}

/// Closest `(t, scene index)` in `(0, t_max)` by brute force.
fn brute_closest(triangles: &[GpuTriangle], ray: &Ray, t_max: f32) -> Option<(f32, u32)> {
    let mut best: Option<(f32, u32)> = None;
    for (i, tri) in triangles.iter().enumerate() {
        if let Some((t, _, _)) = intersect_triangle(ray, tri, t_max)
            && best.is_none_or(|(best_t, _)| t < best_t)
        {
            best = Some((t, i as u32));
        }
    }
    best
}

/// Checks the BVH's triangles, its depth and that every triangle is in some leaf.
fn check_structure(prepared: &PreparedScene, scene: &[GpuTriangle]) {
    // Each BVH slot holds exactly the vertices of the scene triangle it names.
    for (slot, tri) in prepared.triangles.iter().enumerate() {
        let original = &scene[tri.scene_index as usize];
        assert_eq!(
            (tri.v0, tri.v1, tri.v2),
            (original.v0, original.v1, original.v2),
            "slot {slot}"
        );
    }
    // Walk the tree: the longest root-to-leaf path in inner nodes, and leaf coverage.
    let nodes = &prepared.nodes;
    let mut covered = vec![false; scene.len()];
    let mut visited = 0usize;
    let mut deepest = 0u32;
    let mut stack = vec![(0usize, 0u32)];
    while let Some((index, depth)) = stack.pop() {
        visited += 1;
        assert!(visited <= nodes.len(), "the BVH has a cycle");
        let node = &nodes[index];
        if node.count == 0 {
            assert!(node.first as usize + 1 < nodes.len());
            stack.push((node.first as usize, depth + 1));
            stack.push((node.first as usize + 1, depth + 1));
        } else {
            deepest = deepest.max(depth);
            for slot in node.first..node.first + node.count {
                covered[prepared.triangles[slot as usize].scene_index as usize] = true;
            }
        }
    }
    assert!(
        prepared.bvh_depth >= deepest,
        "bvh_depth {} is less than the real depth {deepest}",
        prepared.bvh_depth
    );
    assert!(prepared.bvh_depth as usize <= MAX_BVH_DEPTH);
    if let Some(i) = covered.iter().position(|&c| !c) {
        panic!("triangle {i} is in no leaf");
    }
    // The eight-wide tree has exactly the binary tree's leaves.
    let mut binary: Vec<(u32, u32)> = nodes
        .iter()
        .filter(|n| n.count > 0)
        .map(|n| (n.first, n.count))
        .collect();
    let mut wide: Vec<(u32, u32)> = prepared.bvh8.as_ref().expect("BVH8").leaves().collect();
    binary.sort_unstable();
    wide.sort_unstable();
    assert_eq!(wide, binary, "the BVH8's leaves");
}

#[derive(Default, Debug)]
struct Tally {
    hits: usize,
    misses: usize,
    any_true: usize,
    any_false: usize,
    /// Packets that also walked the eight-wide tree as a packet.
    wide_packets: usize,
}

/// Compares both traversals with the brute force for one ray.
/// `fraction` in `[0, 2)` places a second any-hit limit before or after the closest hit.
fn check_ray(prepared: &PreparedScene, scene: &[GpuTriangle], query: &Query, tally: &mut Tally) {
    let Query {
        ray,
        t_max,
        fraction,
    } = query;
    let t_max = *t_max;
    let what = format!(
        "preset {:?}, ray {ray:?}, t_max {t_max}",
        prepared.bvh_preset
    );
    let expected = brute_closest(scene, ray, t_max);
    let mut hit = Hit::none(t_max);
    traverse_closest(&prepared.nodes, &prepared.triangles, ray, &mut hit);
    check_closest(prepared, scene, query, &hit, &what, tally);
    let wide = prepared.bvh8.as_ref().expect("an eight-wide BVH");
    let wide_closest = |level: Level| {
        let mut hit = Hit::none(t_max);
        bvh8::traverse_closest(level, wide, &prepared.triangles, ray, &mut hit);
        hit
    };
    let wide_hit = wide_closest(levels()[0]);
    for &level in &levels()[1..] {
        assert_eq!(wide_closest(level), wide_hit, "{what}, BVH8 on {level:?}");
    }
    check_closest(
        prepared,
        scene,
        query,
        &wide_hit,
        &format!("{what}, BVH8"),
        tally,
    );

    // Any hit, for the same t_max and for a limit just before or after the closest t.
    let limits = [t_max, expected.map_or(t_max, |(t, _)| t * fraction)];
    for limit in limits {
        let expected_any = brute_closest(scene, ray, limit).is_some();
        let any = traverse_any(&prepared.nodes, &prepared.triangles, ray, limit);
        assert_eq!(any, expected_any, "{what}: any hit before {limit}");
        for level in levels() {
            let wide_any = bvh8::traverse_any(level, wide, &prepared.triangles, ray, limit);
            assert_eq!(
                wide_any, expected_any,
                "{what}: BVH8 on {level:?}, any hit before {limit}"
            );
        }
        if any {
            tally.any_true += 1;
        } else {
            tally.any_false += 1;
        }
    }
}

/// Checks a closest hit found by some traversal against the brute force.
fn check_closest(
    prepared: &PreparedScene,
    scene: &[GpuTriangle],
    query: &Query,
    hit: &Hit,
    what: &str,
    tally: &mut Tally,
) {
    let (ray, t_max) = (&query.ray, query.t_max);
    match brute_closest(scene, ray, t_max) {
        None => {
            assert_eq!(
                hit.kind,
                HitKind::None,
                "{what}: BVH hit {hit:?}, brute force none"
            );
            assert_eq!(hit.t, t_max, "{what}");
            tally.misses += 1;
        }
        Some((t, index)) => {
            assert_eq!(
                hit.kind,
                HitKind::Triangle,
                "{what}: BVH missed, brute force t = {t}"
            );
            let found = prepared.triangles[hit.index as usize].scene_index;
            assert!(
                (hit.t - t).abs() <= 1e-6 * t,
                "{what}: BVH t = {} (triangle {found}), brute force t = {t} (triangle {index})",
                hit.t
            );
            if found != index {
                // Only a tie: the BVH's triangle must be hit at the same t.
                let tie = intersect_triangle(ray, &scene[found as usize], f32::INFINITY);
                assert_eq!(
                    tie.map(|h| h.0),
                    Some(hit.t),
                    "{what}: wrong triangle {found}, expected {index}"
                );
            }
            tally.hits += 1;
        }
    }
}

/// Each lane's closest hit from a packet traversal (`what`) against the brute force.
fn check_lanes(
    prepared: &PreparedScene,
    scene: &[GpuTriangle],
    queries: &[Query],
    hits: &[Hit; LANES],
    what: &str,
    tally: &mut Tally,
) {
    for (lane, query) in queries.iter().enumerate() {
        let what = format!(
            "preset {:?}, {what} of {}, lane {lane}, ray {:?}, t_max {}",
            prepared.bvh_preset,
            queries.len(),
            query.ray,
            query.t_max
        );
        check_closest(prepared, scene, query, &hits[lane], &what, tally);
    }
}

/// The packet traversals on `queries` (at most [`LANES`]), lane by lane against the brute
/// force: closest hit, and any hit before each lane's `t_max` and before its second limit.
fn check_packet(
    prepared: &PreparedScene,
    scene: &[GpuTriangle],
    queries: &[Query],
    tally: &mut Tally,
) {
    let rays: Vec<Ray> = queries.iter().map(|q| q.ray).collect();
    // Each lane's limit; lanes without a ray get none.
    let no_hits = || -> [Hit; LANES] {
        std::array::from_fn(|i| Hit::none(queries.get(i).map_or(f32::INFINITY, |q| q.t_max)))
    };
    let closest = |level| {
        let mut hits = no_hits();
        binary::traverse_closest(
            level,
            &prepared.nodes,
            &prepared.triangles,
            &rays,
            &mut hits,
        );
        hits
    };
    let hits = closest(levels()[0]);
    for &level in &levels()[1..] {
        assert_eq!(closest(level), hits, "packet of {:?} on {level:?}", rays);
    }
    // Rays into one octant with close origins also walk the eight-wide tree as a packet,
    // held to the same oracle.
    let octant = |r: &Ray| r.direction.is_negative_bitmask();
    let coherent = rays.iter().all(|r| octant(r) == octant(&rays[0]));
    if let Some(wide) = prepared
        .bvh8
        .as_ref()
        .filter(|w| coherent && bvh8::packet_is_narrow(w, &rays))
    {
        let closest = |level| {
            let mut hits = no_hits();
            bvh8::traverse_packet_closest(level, wide, &prepared.triangles, &rays, &mut hits);
            hits
        };
        let wide_hits = closest(levels()[0]);
        for &level in &levels()[1..] {
            assert_eq!(
                closest(level),
                wide_hits,
                "wide packet of {rays:?} on {level:?}"
            );
        }
        for (lane, hit) in wide_hits.iter().enumerate().skip(queries.len()) {
            assert_eq!(*hit, Hit::none(f32::INFINITY), "lane {lane} without a ray");
        }
        check_lanes(prepared, scene, queries, &wide_hits, "wide packet", tally);
        tally.wide_packets += 1;
    }
    check_lanes(prepared, scene, queries, &hits, "packet", tally);
    let second: Vec<f32> = queries
        .iter()
        .map(|q| brute_closest(scene, &q.ray, q.t_max).map_or(q.t_max, |(t, _)| t * q.fraction))
        .collect();
    for limits in [queries.iter().map(|q| q.t_max).collect(), second] {
        // Lanes without a ray get a limit that would let them hit anything.
        let mut t_max = [f32::INFINITY; LANES];
        t_max[..limits.len()].copy_from_slice(&limits);
        let any =
            |level| binary::traverse_any(level, &prepared.nodes, &prepared.triangles, &rays, t_max);
        let blocked = any(levels()[0]);
        for &level in &levels()[1..] {
            assert_eq!(any(level), blocked, "packet of {rays:?} on {level:?}");
        }
        assert_eq!(
            blocked >> queries.len(),
            0,
            "lanes without a ray are never blocked"
        );
        for (lane, query) in queries.iter().enumerate() {
            let expected = brute_closest(scene, &query.ray, limits[lane]).is_some();
            assert_eq!(
                blocked >> lane & 1 == 1,
                expected,
                "packet lane {lane}, ray {:?}: any hit before {}",
                query.ray,
                limits[lane]
            );
            if expected {
                tally.any_true += 1;
            } else {
                tally.any_false += 1;
            }
        }
    }
}

/// Coherent packets: from a random eye, 8 rays through a small square of a view of a
/// random triangle, as camera rays are; for half of them the origins too spread over a
/// small square, as an orthographic camera's do.
fn coherent_queries(rng: &mut Lcg, triangles: &[[Vec3; 3]], lo: Vec3, hi: Vec3) -> Vec<Query> {
    let center = 0.5 * (lo + hi);
    let extent = (hi - lo).max_element();
    let eye = center + rng.direction() * extent * rng.range(0.3, 1.5);
    let [a, b, c] = triangles[rng.next_u32() as usize % triangles.len()];
    let target = (a + b + c) / 3.0;
    let forward = (target - eye).normalize();
    let right = forward.cross(Vec3::Y).normalize_or(Vec3::X);
    let up = right.cross(forward);
    let spacing = rng.range(1e-4, 2e-2);
    let origin_spacing = if rng.unit() < 0.5 {
        rng.range(0.0, extent / 512.0)
    } else {
        0.0
    };
    // Half the packets give each lane its own limit, short or infinite: a packet's
    // lanes must not share one.
    let limited = rng.unit() < 0.5;
    (0..LANES)
        .map(|i| {
            let (x, y) = ((i % 4) as f32 - 1.5, (i / 4) as f32 - 0.5);
            let t_max = if limited && rng.unit() < 0.6 {
                rng.range(0.0, extent)
            } else {
                f32::INFINITY
            };
            Query {
                ray: Ray {
                    origin: eye + origin_spacing * (x * right + y * up),
                    direction: (forward + spacing * (x * right + y * up)).normalize(),
                },
                t_max,
                fraction: rng.range(0.0, 2.0),
            }
        })
        .collect()
}

/// Rays of every kind: from outside the bounds toward random triangles, from inside the
/// bounds in random directions, away from the scene (misses), along the axes (a zero
/// direction component), with short and infinite `t_max`.
fn queries(rng: &mut Lcg, triangles: &[[Vec3; 3]], lo: Vec3, hi: Vec3, count: usize) -> Vec<Query> {
    let center = 0.5 * (lo + hi);
    let extent = (hi - lo).max_element();
    let mut rays = Vec::with_capacity(count);
    for i in 0..count {
        let ray = match i % 5 {
            // Aimed at a point of a random triangle, from well outside the bounds or from
            // inside them.
            0 | 1 => {
                let [a, b, c] = triangles[rng.next_u32() as usize % triangles.len()];
                let (u, v) = (rng.unit(), rng.unit());
                let (u, v) = if u + v > 1.0 {
                    (1.0 - u, 1.0 - v)
                } else {
                    (u, v)
                };
                let target = a + u * (b - a) + v * (c - a);
                let origin = if i % 5 == 0 {
                    center + rng.direction() * extent * 1.5
                } else {
                    lo + (hi - lo) * Vec3::new(rng.unit(), rng.unit(), rng.unit())
                };
                Ray {
                    origin,
                    direction: (target - origin).normalize(),
                }
            }
            // From inside the bounds, any direction.
            2 => Ray {
                origin: lo + (hi - lo) * Vec3::new(rng.unit(), rng.unit(), rng.unit()),
                direction: rng.direction(),
            },
            // From outside, pointing away from the scene: a miss.
            3 => {
                let out = rng.direction();
                Ray {
                    origin: center + out * extent * 1.5,
                    direction: (out + 0.3 * rng.direction()).normalize(),
                }
            }
            // Along an axis from inside: two direction components are exactly zero, of
            // either sign.
            _ => {
                let mut direction = Vec3::splat(if rng.unit() < 0.5 { 0.0 } else { -0.0 });
                direction[rng.next_u32() as usize % 3] = if rng.unit() < 0.5 { 1.0 } else { -1.0 };
                Ray {
                    origin: lo + (hi - lo) * Vec3::new(rng.unit(), rng.unit(), rng.unit()),
                    direction,
                }
            }
        };
        let t_max = if rng.unit() < 0.25 {
            rng.range(0.0, extent)
        } else {
            f32::INFINITY
        };
        let fraction = rng.range(0.0, 2.0);
        rays.push(Query {
            ray,
            t_max,
            fraction,
        });
    }
    rays
}

/// A ray, its `t_max`, and where to put a second any-hit limit relative to the closest
/// hit (`fraction × t`).
struct Query {
    ray: Ray,
    t_max: f32,
    fraction: f32,
}

#[test]
fn every_preset_matches_brute_force_on_random_triangles() {
    let mut rng = Lcg(0x5eed_0001);
    let triangles = random_triangles(&mut rng, 3000);
    let scene = scene_of(&triangles);
    let brute = scene_triangles(&scene);
    let bounds = scene.bounds();
    let queries = queries(&mut rng, &triangles, bounds.min, bounds.max, 3000);
    for preset in BvhPreset::ALL {
        let prepared = prepare(&scene, preset);
        assert_eq!(prepared.bvh_preset, preset);
        check_structure(&prepared, &brute);
        let mut tally = Tally::default();
        for query in &queries {
            check_ray(&prepared, &brute, query, &mut tally);
        }
        // Packets of 1 to 8 of the same random rays, then coherent packets.
        let mut rest = &queries[..];
        let mut size = 0;
        while !rest.is_empty() {
            size = size % LANES + 1;
            let (packet, tail) = rest.split_at(size.min(rest.len()));
            check_packet(&prepared, &brute, packet, &mut tally);
            rest = tail;
        }
        for _ in 0..200 {
            let packet = coherent_queries(&mut rng, &triangles, bounds.min, bounds.max);
            check_packet(&prepared, &brute, &packet, &mut tally);
        }
        // The ray mix exercised both outcomes of both queries.
        assert!(
            tally.hits > 1000
                && tally.misses > 500
                && tally.any_true > 1000
                && tally.any_false > 1000
                && tally.wide_packets > 100,
            "{preset:?}: {tally:?}"
        );
    }
}

#[test]
fn the_default_preset_is_fast_below_half_a_million_triangles() {
    use crate::bvh::AUTO_FAST_BELOW;
    assert_eq!(AUTO_FAST_BELOW, 524_288);
    assert_eq!(BvhPreset::default(), BvhPreset::Auto);
    assert_eq!(BvhPreset::Auto.resolve(0), BvhPreset::Fast);
    assert_eq!(
        BvhPreset::Auto.resolve(AUTO_FAST_BELOW - 1),
        BvhPreset::Fast
    );
    assert_eq!(
        BvhPreset::Auto.resolve(AUTO_FAST_BELOW),
        BvhPreset::VeryFast
    );
    for preset in BvhPreset::ALL {
        assert_eq!(preset.resolve(0), preset);
        assert_eq!(preset.resolve(usize::MAX), preset);
    }
    // A prepared scene names the preset it was built with, not `auto`.
    let mut rng = Lcg(0x5eed_0002);
    let scene = scene_of(&random_triangles(&mut rng, 100));
    let prepared = prepare(&scene, BvhPreset::Auto);
    assert_eq!(prepared.bvh_preset, BvhPreset::Fast);
    assert_eq!(prepared.bvh_preset.name(), "fast");
}

#[test]
fn empty_scene_has_no_nodes_and_no_hits() {
    let prepared = prepare(&Scene::default(), BvhPreset::default());
    assert!(prepared.nodes.is_empty() && prepared.triangles.is_empty());
    let ray = Ray {
        origin: Vec3::ZERO,
        direction: Vec3::X,
    };
    let mut hit = Hit::none(f32::INFINITY);
    traverse_closest(&prepared.nodes, &prepared.triangles, &ray, &mut hit);
    assert_eq!(hit.kind, HitKind::None);
    assert!(!traverse_any(
        &prepared.nodes,
        &prepared.triangles,
        &ray,
        f32::INFINITY
    ));
}

#[test]
fn flight_helmet_matches_brute_force() {
    let scene = Scene::load(Path::new("tests/data/FlightHelmet/FlightHelmet.gltf")).expect("load");
    let brute = scene_triangles(&scene);
    assert_eq!(brute.len(), scene.triangle_count());
    let prepared = prepare(&scene, BvhPreset::default());
    check_structure(&prepared, &brute);

    let mut rng = Lcg(0x5eed_0002);
    let triangles: Vec<[Vec3; 3]> = brute
        .iter()
        .map(|t| [t.v0, t.v1, t.v2].map(Vec3::from))
        .collect();
    let bounds = scene.bounds();
    let mut tally = Tally::default();
    let random = queries(&mut rng, &triangles, bounds.min, bounds.max, 500);
    for query in &random {
        check_ray(&prepared, &brute, query, &mut tally);
    }
    for packet in random.chunks(LANES) {
        check_packet(&prepared, &brute, packet, &mut tally);
    }
    for _ in 0..60 {
        let packet = coherent_queries(&mut rng, &triangles, bounds.min, bounds.max);
        check_packet(&prepared, &brute, &packet, &mut tally);
    }
    assert!(
        tally.hits > 150 && tally.misses > 50 && tally.wide_packets > 30,
        "{tally:?}"
    );
}

/// A leaf longer than a SIMD batch (no preset builds one: obvhs keeps leaves to eight
/// triangles). The eight-wide tree tests it eight triangles at a time and must keep what
/// the scalar loop over the leaf keeps: the nearest hit, the first of equals, wherever
/// the batches split the leaf.
#[test]
fn a_leaf_longer_than_a_batch_keeps_the_scalar_loops_hit() {
    // Squares across the z axis, two triangles each, at the given depths.
    let leaf = |depths: &[f32]| -> Vec<GpuTriangle> {
        depths
            .iter()
            .flat_map(|&z| {
                let [a, b, c, d] =
                    [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]].map(|[x, y]| [x, y, z]);
                [[a, b, c], [a, c, d]]
            })
            .map(|[v0, v1, v2]| GpuTriangle {
                v0,
                v1,
                v2,
                ..GpuTriangle::default()
            })
            .collect()
    };
    let node = |first: u32, count: u32, tris: &[GpuTriangle]| {
        let corners = tris.iter().flat_map(|t| [t.v0, t.v1, t.v2]).map(Vec3::from);
        let (lo, hi) = corners.fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p), hi.max(p))
        });
        crate::bvh::BvhNode {
            aabb_min: lo.to_array(),
            first,
            aabb_max: hi.to_array(),
            count,
        }
    };
    let ray = Ray {
        origin: Vec3::new(0.3, 0.2, -5.0),
        direction: Vec3::Z,
    };
    // Nearest in the second batch; equal nearest within one batch, and in two batches;
    // nearest in the third.
    for depths in [
        &[5.0, 4.0, 6.0, 3.0, 7.0, 1.0, 8.0][..],
        &[3.0, 2.0, 2.0, 5.0, 6.0][..],
        &[2.0, 4.0, 6.0, 3.0, 2.0, 9.0, 8.0][..],
        &[9.0, 8.0, 7.0, 6.0, 5.0, 4.0, 3.0, 2.0, 1.5, 1.0, 3.0][..],
    ] {
        let long = leaf(depths);
        let short = leaf(&[10.0]);
        let all: Vec<GpuTriangle> = long.iter().chain(&short).copied().collect();
        let (n, m) = (long.len() as u32, short.len() as u32);
        let nodes = [node(1, 0, &all), node(0, n, &long), node(n, m, &short)];
        let wide = crate::bvh::eight::Bvh8::collapse(&nodes).expect("a wide tree");
        let mut expected = Hit::none(f32::INFINITY);
        for (i, tri) in all.iter().enumerate() {
            if let Some((t, u, v)) = intersect_triangle(&ray, tri, expected.t) {
                expected = Hit {
                    t,
                    kind: HitKind::Triangle,
                    index: i as u32,
                    u,
                    v,
                };
            }
        }
        assert_eq!(expected.kind, HitKind::Triangle);
        for level in levels() {
            let mut hit = Hit::none(f32::INFINITY);
            bvh8::traverse_closest(level, &wide, &all, &ray, &mut hit);
            assert_eq!(hit, expected, "depths {depths:?} on {level:?}");
            assert!(bvh8::traverse_any(level, &wide, &all, &ray, f32::INFINITY));
            assert!(!bvh8::traverse_any(level, &wide, &all, &ray, expected.t));
        }
    }
}
