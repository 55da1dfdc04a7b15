//! The tree for triangles the quality builders cannot separate.
//!
//! Many copies of one triangle, or of one mesh at one place, have equal boxes and
//! centroids: PLOC merges them one by one into a chain as deep as there are copies,
//! deeper than the traversals' stacks. A median split bounds the depth by the number of
//! triangles alone.

use glam::Vec3A;
use obvhs::aabb::Aabb;
use obvhs::bvh2::{Bvh2, node::Bvh2Node};

use glam::Vec3;

/// A binary tree of one triangle a leaf, each inner node splitting its triangles in two
/// halves by their centroids along the longest axis of the centroids' box: ⌈log₂ n⌉
/// levels deep, whatever the triangles.
pub(super) fn median_split(triangles: &[[Vec3; 3]]) -> Bvh2 {
    let boxes: Vec<Aabb> = triangles
        .iter()
        .map(|t| Aabb::from_points(&t.map(Vec3A::from)))
        .collect();
    let centroids: Vec<Vec3A> = boxes.iter().map(Aabb::center).collect();
    let mut order: Vec<u32> = (0..triangles.len() as u32).collect();
    let mut nodes = vec![Bvh2Node::default()];
    let mut pending = vec![(0usize, 0usize, triangles.len())];
    while let Some((node, start, end)) = pending.pop() {
        let slice = &mut order[start..end];
        let aabb = slice
            .iter()
            .fold(Aabb::empty(), |b, &i| b.union(&boxes[i as usize]));
        if slice.len() == 1 {
            nodes[node] = Bvh2Node {
                aabb,
                prim_count: 1,
                first_index: start as u32,
                ..Bvh2Node::default()
            };
            continue;
        }
        let mut centroid_box = Aabb::empty();
        for &i in slice.iter() {
            centroid_box.extend(centroids[i as usize]);
        }
        let axis = centroid_box.largest_axis();
        let half = slice.len() / 2;
        slice.select_nth_unstable_by(half, |&a, &b| {
            centroids[a as usize][axis].total_cmp(&centroids[b as usize][axis])
        });
        let first_child = nodes.len();
        nodes.extend([Bvh2Node::default(); 2]);
        nodes[node] = Bvh2Node {
            aabb,
            prim_count: 0,
            first_index: first_child as u32,
            ..Bvh2Node::default()
        };
        pending.push((first_child, start, start + half));
        pending.push((first_child + 1, start + half, end));
    }
    Bvh2 {
        nodes,
        primitive_indices: order,
        ..Bvh2::default()
    }
}

/// The largest number of inner nodes on a root-to-leaf path of `bvh`.
pub(super) fn depth(bvh: &Bvh2) -> usize {
    let mut deepest = 0;
    let mut stack = vec![(0usize, 0usize)];
    while let Some((index, depth)) = stack.pop() {
        let Some(node) = bvh.nodes.get(index) else {
            continue;
        };
        if node.prim_count == 0 {
            stack.push((node.first_index as usize, depth + 1));
            stack.push((node.first_index as usize + 1, depth + 1));
        } else {
            deepest = deepest.max(depth);
        }
    }
    deepest
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn copies_of_one_triangle_make_a_shallow_tree_holding_each_once() {
        let triangle = [Vec3::ZERO, Vec3::X, Vec3::Y];
        for n in [1usize, 2, 3, 300, 1000] {
            let bvh = median_split(&vec![triangle; n]);
            // Known answer: a balanced binary tree of n leaves.
            assert_eq!(depth(&bvh), (n as f64).log2().ceil() as usize, "{n}");
            let mut seen: Vec<u32> = bvh
                .nodes
                .iter()
                .filter(|node| node.prim_count == 1)
                .map(|node| bvh.primitive_indices[node.first_index as usize])
                .collect();
            seen.sort_unstable();
            assert_eq!(seen, (0..n as u32).collect::<Vec<_>>(), "{n}");
        }
    }
}
