//! The GPU's wide tree against obvhs's own conversion.
//!
//! Oracle: obvhs's `bvh2_to_cwbvh`, the reference implementation of the same cost-optimal
//! collapse (Ylitie et al. 2017) that `crate::bvh::wide::collapse` reimplements for
//! speed. Given the same binary tree, the two must make the same wide tree: every node
//! field and the triangle order, bit for bit, ties between equal costs included (a
//! regular grid of equal triangles makes many).

use crate::abi::GpuWideNode;
use crate::bvh::wide;
use crate::test_support::{Lcg, random_triangles};
use glam::Vec3;
use obvhs::BvhBuildParams;
use obvhs::aabb::Aabb;
use obvhs::bvh2::Bvh2;
use obvhs::bvh2::reinsertion::ReinsertionOptimizer;
use obvhs::cwbvh::bvh2_to_cwbvh::bvh2_to_cwbvh;
use obvhs::ploc::PlocBuilder;

/// obvhs's binary tree of one triangle a leaf, as `crate::bvh::build` makes it.
fn binary_tree(triangles: &[[Vec3; 3]]) -> Bvh2 {
    let params = BvhBuildParams::fast_build();
    let boxes: Vec<Aabb> = triangles
        .iter()
        .map(|[a, b, c]| Aabb::new(a.min(*b).min(*c).into(), a.max(*b).max(*c).into()))
        .collect();
    let mut bvh = PlocBuilder::with_capacity(boxes.len()).build(
        params.ploc_search_distance,
        &boxes,
        (0..boxes.len() as u32).collect::<Vec<_>>(),
        params.sort_precision,
        params.search_depth_threshold,
    );
    ReinsertionOptimizer::default().run(&mut bvh, params.reinsertion_batch_ratio, None);
    bvh
}

/// The number of nodes on the longest root-to-leaf path.
fn depth(nodes: &[GpuWideNode], index: u32) -> u32 {
    let node = &nodes[index as usize];
    let inner = node.e_imask[3].count_ones();
    1 + (0..inner)
        .map(|k| depth(nodes, node.child_base + k))
        .max()
        .unwrap_or(0)
}

fn assert_same_as_obvhs(triangles: &[[Vec3; 3]], max_leaf: u32, what: &str) {
    let bvh = binary_tree(triangles);
    let reference = bvh2_to_cwbvh(&bvh, max_leaf, true, false);
    let ours = wide::collapse(&bvh, max_leaf);
    assert_eq!(ours.depth, depth(&ours.nodes, 0), "{what}: depth");
    assert_same_tree(&ours, &reference, what);
}

fn assert_same_tree(ours: &crate::bvh::WideBvh, reference: &obvhs::cwbvh::CwBvh, what: &str) {
    assert_eq!(
        ours.nodes.len(),
        reference.nodes.len(),
        "{what}: node count"
    );
    for (index, (a, b)) in ours.nodes.iter().zip(&reference.nodes).enumerate() {
        let b = GpuWideNode {
            p: b.p.into(),
            e_imask: [b.e[0], b.e[1], b.e[2], b.imask],
            child_base: b.child_base_idx,
            primitive_base: b.primitive_base_idx,
            meta: b.child_meta,
            min_x: b.child_min_x,
            max_x: b.child_max_x,
            min_y: b.child_min_y,
            max_y: b.child_max_y,
            min_z: b.child_min_z,
            max_z: b.child_max_z,
        };
        assert_eq!(*a, b, "{what}: node {index}");
    }
    assert_eq!(
        ours.primitive_order, reference.primitive_indices,
        "{what}: triangle order"
    );
}

#[test]
fn the_wide_collapse_makes_obvhs_tree_from_random_triangles() {
    let mut rng = Lcg(0x5eed_0003);
    for count in [1, 2, 3, 4, 9, 100, 5000] {
        let triangles = random_triangles(&mut rng, count);
        for max_leaf in 1..=3 {
            assert_same_as_obvhs(&triangles, max_leaf, &format!("{count} triangles"));
        }
    }
}

#[test]
fn the_wide_collapse_makes_obvhs_tree_from_a_grid_of_equal_triangles() {
    let mut triangles = Vec::new();
    for i in 0..40 {
        for j in 0..40 {
            let corner = Vec3::new(i as f32, 0.0, j as f32);
            triangles.push([corner, corner + Vec3::X, corner + Vec3::Z]);
            triangles.push([
                corner + Vec3::X,
                corner + Vec3::X + Vec3::Z,
                corner + Vec3::Z,
            ]);
        }
    }
    assert_same_as_obvhs(&triangles, 3, "grid");
}

#[test]
fn the_wide_collapse_makes_obvhs_tree_from_degenerate_triangles() {
    let mut triangles = vec![[Vec3::ZERO, Vec3::X, Vec3::Y]; 64];
    for i in 0..200 {
        let a = Vec3::new(i as f32 * 0.25, (i % 7) as f32, 0.0);
        // A segment, a point, and a triangle flat in z.
        triangles.push([a, a + Vec3::X, a + 2.0 * Vec3::X]);
        triangles.push([a; 3]);
        triangles.push([a, a + Vec3::Y, a + Vec3::X]);
    }
    for max_leaf in 1..=3 {
        assert_same_as_obvhs(&triangles, max_leaf, "degenerate triangles");
    }
}

#[test]
fn the_wide_collapse_makes_the_same_tree_on_any_number_of_parallel_levels() {
    let triangles = random_triangles(&mut Lcg(0x5eed_0004), 20_000);
    let bvh = binary_tree(&triangles);
    let reference = bvh2_to_cwbvh(&bvh, 3, true, false);
    for decide_levels in [0, 1, 8, 30] {
        for build_levels in [0, 1, 2, 3] {
            let ours = wide::collapse_with(&bvh, 3, decide_levels, build_levels);
            let what = format!("{decide_levels} decided, {build_levels} built in parallel");
            assert_eq!(ours.depth, depth(&ours.nodes, 0), "{what}: depth");
            assert_same_tree(&ours, &reference, &what);
        }
    }
}

#[test]
fn the_wide_collapse_of_a_tree_of_one_triangle_is_one_leaf() {
    let bvh = binary_tree(&[[Vec3::ZERO, Vec3::X, Vec3::Y]]);
    let tree = wide::collapse(&bvh, 3);
    assert_eq!(tree.nodes.len(), 1);
    assert_eq!(tree.primitive_order, [0]);
    assert_eq!(tree.nodes[0].meta.iter().filter(|&&m| m != 0).count(), 1);
    assert_eq!(tree.depth, 1);
}

/// The GPU's wide tree keeps every triangle in the boxes above it: each child box, decoded
/// as the kernels decode it, holds every vertex of every triangle below it (brute force
/// over the subtree), and the leaves refer to every triangle slot exactly once.
#[test]
fn wide_nodes_hold_their_triangles() {
    for path in [
        "tests/data/Duck/Duck.gltf",
        "tests/data/FlightHelmet/FlightHelmet.gltf",
    ] {
        let scene = crate::scene::Scene::load(std::path::Path::new(path)).unwrap();
        let prepared = crate::prepare(&scene, &crate::RenderOptions::default()).unwrap();
        let nodes = &prepared.wide_nodes;
        let triangles = prepared.gpu_triangles();
        let mut seen = vec![0u32; triangles.len()];
        // The triangle slots below node `index`, each counted in `seen` once.
        fn slots_below(nodes: &[GpuWideNode], index: u32, seen: &mut [u32]) -> Vec<u32> {
            let n = &nodes[index as usize];
            let mut out = Vec::new();
            for c in 0..8 {
                out.extend(child_slots(nodes, n, c, seen));
            }
            out
        }
        fn child_slots(
            nodes: &[GpuWideNode],
            n: &GpuWideNode,
            c: usize,
            seen: &mut [u32],
        ) -> Vec<u32> {
            let meta = n.meta[c] as u32;
            if meta == 0 {
                return Vec::new();
            }
            if meta & 0b1_1000 == 0b1_1000 {
                let slot = meta & 0b111;
                let below = (n.e_imask[3] as u32 & ((1 << slot) - 1)).count_ones();
                return slots_below(nodes, n.child_base + below, seen);
            }
            let first = n.primitive_base + (meta & 0b1_1111);
            let count = (meta >> 5).count_ones();
            (first..first + count)
                .inspect(|&s| seen[s as usize] += 1)
                .collect()
        }
        for (index, n) in nodes.iter().enumerate() {
            let cell: [f32; 3] =
                std::array::from_fn(|a| f32::from_bits((n.e_imask[a] as u32) << 23));
            for c in 0..8 {
                if n.meta[c] == 0 {
                    continue;
                }
                let lo = [n.min_x[c], n.min_y[c], n.min_z[c]];
                let hi = [n.max_x[c], n.max_y[c], n.max_z[c]];
                let mut scratch = vec![0u32; triangles.len()];
                for slot in child_slots(nodes, n, c, &mut scratch) {
                    let t = &triangles[slot as usize];
                    for v in [t.v0, t.v1, t.v2] {
                        for a in 0..3 {
                            let (min, max) = (
                                lo[a] as f32 * cell[a] + n.p[a],
                                hi[a] as f32 * cell[a] + n.p[a],
                            );
                            assert!(
                                min <= v[a] && v[a] <= max,
                                "{path} node {index} child {c} axis {a}: {} outside [{min}, {max}]",
                                v[a]
                            );
                        }
                    }
                }
            }
        }
        slots_below(nodes, 0, &mut seen);
        assert!(
            seen.iter().all(|&k| k == 1),
            "{path}: a triangle slot is reached {} times",
            seen.iter().find(|&&k| k != 1).unwrap()
        );
        let mut scene_order: Vec<u32> = triangles.iter().map(|t| t.scene_index).collect();
        scene_order.sort_unstable();
        assert!(
            scene_order
                .iter()
                .copied()
                .eq(0..prepared.triangle_indices.len() as u32),
            "{path}: the wide tree's triangles are not the scene's, once each"
        );
    }
}
