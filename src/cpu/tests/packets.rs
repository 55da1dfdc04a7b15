//! Packets of rays against the same rays one at a time, on whole scenes with planes,
//! spheres and meshes: camera rays and shadow rays (coherent packets) and random rays
//! (scattered packets, traced lane by lane).
//!
//! Oracle: the planes and spheres, then the scalar traversal of the binary BVH (the
//! GPU's algorithm), which `brute_force.rs` holds to a loop over every
//! triangle. Each lane must report the same hit at the same `t`, bit for bit; where two
//! triangles are hit at exactly the same `t`, either may be reported. Scattered packets
//! go through the eight-wide tree, so they check it against the binary one on whole
//! scenes. Every SIMD level the processor runs must give the same hits bit for bit.

use std::path::Path;

use crate::abi::HitKind;
use crate::abi::{GpuRay, GpuRayHit};
use crate::bench::{primary_rays, random_rays, shadow_rays};
use crate::cpu::bvh8;
use crate::cpu::packet::{self, LANES};
use crate::cpu::simd::{levels, name};
use crate::cpu::traverse::{self, Hit, Ray};
use crate::{PreparedScene, RenderOptions, Scene};
use glam::Vec3;

fn prepared(scene: &Scene) -> PreparedScene {
    crate::prepare(
        scene,
        &RenderOptions {
            width: Some(96),
            height: Some(64),
            ..RenderOptions::default()
        },
    )
    .expect("prepare")
}

fn ray_of(r: &GpuRay) -> Ray {
    Ray {
        origin: Vec3::from(r.origin),
        direction: Vec3::from(r.direction),
    }
}

fn same_hit(scene: &PreparedScene, ray: &Ray, packet: &Hit, single: &Hit) -> bool {
    if packet == single {
        return true;
    }
    // A tie between two triangles at exactly the same distance.
    packet.kind == HitKind::Triangle
        && single.kind == HitKind::Triangle
        && packet.t == single.t
        && traverse::intersect_triangle(ray, &scene.triangles[packet.index as usize], f32::MAX)
            .is_some_and(|(t, _, _)| t == packet.t)
}

/// The oracle's closest hit: planes and spheres, then the binary BVH one ray at a time.
fn binary_closest(scene: &PreparedScene, ray: &Ray, t_max: f32) -> Hit {
    let mut hit = traverse::closest_analytic(scene, ray, t_max);
    traverse::traverse_closest(&scene.nodes, &scene.triangles, ray, &mut hit);
    hit
}

fn binary_any(scene: &PreparedScene, ray: &Ray, t_max: f32) -> bool {
    traverse::any_analytic(scene, ray, t_max)
        || traverse::traverse_any(&scene.nodes, &scene.triangles, ray, t_max)
}

/// The oracle's closest hit of each of `rays`, as the trace kernel writes it.
fn single_hits(scene: &PreparedScene, rays: &[GpuRay]) -> Vec<GpuRayHit> {
    rays.iter()
        .map(|r| {
            let hit = binary_closest(scene, &ray_of(r), r.t_max);
            GpuRayHit {
                t: hit.t,
                kind: hit.kind.code(),
                index: hit.index,
                walk: 0,
            }
        })
        .collect()
}

/// Closest and any hit of `rays` in packets of 1 to 8, against one at a time. Returns how
/// many rays hit something and how many shadow queries were blocked.
fn check(scene: &PreparedScene, rays: &[GpuRay], what: &str) -> (usize, usize) {
    let (mut hits, mut blocked) = (0, 0);
    let mut rest = rays;
    let mut size = LANES - 1;
    while !rest.is_empty() {
        size = size % LANES + 1;
        let (chunk, tail) = rest.split_at(size.min(rest.len()));
        rest = tail;
        let lanes: Vec<Ray> = chunk.iter().map(ray_of).collect();
        let t_max: Vec<f32> = chunk.iter().map(|r| r.t_max).collect();
        let found = packet::closest_hit(scene, &lanes, &t_max);
        let any = packet::any_hit(scene, &lanes, &t_max);
        // Every SIMD level finds the same hits, bit for bit.
        for level in levels() {
            assert_eq!(
                packet::closest_hit_at(level, scene, &lanes, &t_max),
                found,
                "{what}: {level:?}"
            );
            assert_eq!(
                packet::any_hit_at(level, scene, &lanes, &t_max),
                any,
                "{what}: {level:?}"
            );
        }
        assert_eq!(
            any >> chunk.len(),
            0,
            "{what}: a lane without a ray is blocked"
        );
        for (lane, ray) in lanes.iter().enumerate() {
            let single = binary_closest(scene, ray, t_max[lane]);
            assert!(
                same_hit(scene, ray, &found[lane], &single),
                "{what}: lane {lane} of {}, {ray:?}: packet {:?}, single {single:?}",
                chunk.len(),
                found[lane]
            );
            let single_any = binary_any(scene, ray, t_max[lane]);
            assert_eq!(
                any >> lane & 1 == 1,
                single_any,
                "{what}: lane {lane} of {}, {ray:?}: any hit before {}",
                chunk.len(),
                t_max[lane]
            );
            hits += (single.kind != HitKind::None) as usize;
            blocked += single_any as usize;
        }
    }
    (hits, blocked)
}

fn check_scene(scene: &Scene, name: &str) {
    let prepared = prepared(scene);
    let primary = primary_rays(&prepared);
    let single = single_hits(&prepared, &primary);
    let shadow = shadow_rays(&prepared, &primary, &single);
    let bounds = scene.bounds();
    let random = random_rays((bounds.min, bounds.max), 2000);

    let (hits, _) = check(&prepared, &primary, &format!("{name} camera rays"));
    assert!(hits > primary.len() / 20, "{name}: {hits} camera rays hit");
    let (_, blocked) = check(&prepared, &shadow, &format!("{name} shadow rays"));
    assert!(
        blocked > 0 && blocked < shadow.len(),
        "{name}: {blocked} of {} shadow rays blocked",
        shadow.len()
    );
    let (hits, _) = check(&prepared, &random, &format!("{name} random rays"));
    assert!(hits > 100, "{name}: {hits} random rays hit");
}

#[test]
fn default_scene_packets_match_single_rays() {
    let scene = crate::scene::builtin::default_scene().expect("default scene");
    check_scene(&scene, "default");
}

#[test]
fn flight_helmet_packets_match_single_rays() {
    let scene = Scene::load(Path::new("tests/data/FlightHelmet/FlightHelmet.gltf")).expect("load");
    check_scene(&scene, "FlightHelmet");
}

/// The checks above go through the eight-wide packet traversal only where a packet counts
/// as narrow: camera packets must, and shadow packets from scattered hit points must not
/// (their bounds would enter most of the tree).
#[test]
fn camera_packets_walk_the_wide_tree_and_scattered_ones_the_binary_tree() {
    let scene = Scene::load(Path::new("tests/data/FlightHelmet/FlightHelmet.gltf")).expect("load");
    let prepared = prepared(&scene);
    let wide = prepared.bvh8.as_ref().expect("an eight-wide tree");
    let primary = primary_rays(&prepared);
    for block in primary.chunks(LANES) {
        let rays: Vec<Ray> = block.iter().map(ray_of).collect();
        assert!(
            bvh8::packet_is_narrow(wide, &rays),
            "camera packet {rays:?}"
        );
    }
    let hits = single_hits(&prepared, &primary);
    let shadow = shadow_rays(&prepared, &primary, &hits);
    let scattered = shadow
        .chunks(LANES)
        .filter(|block| {
            let rays: Vec<Ray> = block.iter().map(ray_of).collect();
            !bvh8::packet_is_narrow(wide, &rays)
        })
        .count();
    assert!(scattered > 0, "no shadow packet counts as scattered");

    // And the wide packet traversal on its own, against single rays through the binary
    // tree, on every camera packet that points into one octant (all of them here: the
    // frame's centre lines fall between blocks).
    let octant = |r: &Ray| r.direction.is_negative_bitmask();
    let mut coherent = 0;
    for block in primary.chunks(LANES) {
        let rays: Vec<Ray> = block.iter().map(ray_of).collect();
        if !rays.iter().all(|r| octant(r) == octant(&rays[0])) {
            continue;
        }
        coherent += 1;
        let at = |level| {
            let mut hits = [Hit::none(f32::INFINITY); LANES];
            bvh8::traverse_packet_closest(level, wide, &prepared.triangles, &rays, &mut hits);
            hits
        };
        let found = at(levels()[0]);
        for level in levels() {
            assert_eq!(at(level), found, "{}", name(level));
        }
        for (lane, ray) in rays.iter().enumerate() {
            let mut single = Hit::none(f32::INFINITY);
            traverse::traverse_closest(&prepared.nodes, &prepared.triangles, ray, &mut single);
            assert!(
                same_hit(&prepared, ray, &found[lane], &single),
                "lane {lane}, {ray:?}: packet {:?}, single {single:?}",
                found[lane]
            );
        }
    }
    assert_eq!(
        coherent,
        primary.len() / LANES,
        "camera packets in one octant"
    );
}

#[test]
fn primary_blocks_list_every_pixel_once() {
    for (width, height) in [(1, 1), (4, 2), (7, 5), (96, 64), (13, 1), (1, 9)] {
        let pixels = crate::bench::primary_pixels(width, height);
        let mut seen = vec![false; (width * height) as usize];
        for &(x, y) in &pixels {
            assert!(
                x < width && y < height,
                "{width}x{height}: pixel ({x}, {y})"
            );
            let i = (y * width + x) as usize;
            assert!(!seen[i], "{width}x{height}: pixel ({x}, {y}) twice");
            seen[i] = true;
        }
        assert_eq!(pixels.len(), seen.len(), "{width}x{height}");
        // Within a full block, consecutive pixels stay within the 4 x 2 block.
        if width >= 4 && height >= 2 {
            assert_eq!(
                &pixels[..8],
                &[
                    (0, 0),
                    (1, 0),
                    (2, 0),
                    (3, 0),
                    (0, 1),
                    (1, 1),
                    (2, 1),
                    (3, 1)
                ]
            );
        }
    }
}

/// The cross-level checks above compare something: where the processor has AVX2 and the
/// build's baseline is below it, both levels are run.
#[test]
fn avx2_and_the_baseline_are_both_checked_where_the_processor_has_avx2() {
    #[cfg(all(target_arch = "x86_64", not(target_feature = "avx2")))]
    if std::arch::is_x86_feature_detected!("avx2") {
        let names: Vec<&str> = levels().into_iter().map(name).collect();
        assert_eq!(names, ["avx2", "sse2"]);
    }
}

/// The harness's shadow rays start just off the surface their camera ray hit, on the
/// camera's side: for each triangle hit (named by its scene index, as the trace reports
/// it), the origin lies above the plane of that triangle's own vertices, toward the
/// camera, by no more than the offset. A shadow ray from another triangle's surface
/// would start anywhere.
#[test]
fn shadow_rays_start_off_the_triangle_hit() {
    let scene = Scene::load(Path::new("tests/data/FlightHelmet/FlightHelmet.gltf")).unwrap();
    let prepared = prepared(&scene);
    let primary = primary_rays(&prepared);
    let hits = crate::cpu::trace(&prepared, &primary, crate::abi::Query::Closest);
    let shadow = shadow_rays(&prepared, &primary, &hits);
    assert_eq!(prepared.lights.len(), 1, "one shadow ray a hit");
    let hit_rays: Vec<(&GpuRay, &GpuRayHit)> = primary
        .iter()
        .zip(&hits)
        .filter(|(_, h)| h.kind != HitKind::None.code())
        .collect();
    assert_eq!(hit_rays.len(), shadow.len());
    let mut triangles = 0;
    for ((ray, hit), s) in hit_rays.into_iter().zip(&shadow) {
        if hit.kind != HitKind::Triangle.code() {
            continue;
        }
        triangles += 1;
        let [a, b, c] = prepared.triangle_indices[hit.index as usize]
            .vertices
            .map(|v| Vec3::from(prepared.vertices[v as usize].position));
        let mut n = (b - a).cross(c - a).normalize();
        if n.dot(Vec3::from(ray.direction)) > 0.0 {
            n = -n;
        }
        let p = Vec3::from(ray.origin) + hit.t * Vec3::from(ray.direction);
        let height = (Vec3::from(s.origin) - a).dot(n);
        let offset = crate::cpu::shading::shadow_offset(p);
        assert!(
            height > 0.0 && height < 2.0 * offset,
            "a shadow ray starts {height} off triangle {}, for an offset of {offset}",
            hit.index
        );
    }
    assert!(triangles > 100, "only {triangles} triangle hits");
}
