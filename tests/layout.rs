//! The GPU's wide tree as the kernels decode it: every child box holds the triangles
//! below it.

use specula::abi::GpuWideNode;

/// The GPU's wide tree keeps every triangle in the boxes above it: each child box, decoded
/// as the kernels decode it, holds every vertex of every triangle below it (brute force
/// over the subtree), and the leaves refer to every triangle slot exactly once.
#[test]
fn wide_nodes_hold_their_triangles() {
    for path in [
        "tests/data/Duck/Duck.gltf",
        "tests/data/FlightHelmet/FlightHelmet.gltf",
    ] {
        let scene = specula::scene::Scene::load(std::path::Path::new(path)).unwrap();
        let prepared = specula::prepare(&scene, &specula::RenderOptions::default()).unwrap();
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
