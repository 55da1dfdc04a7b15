//! The CPU's eight-wide tree: the binary BVH's nodes collapsed so that each node holds
//! up to eight children, whose boxes the CPU's walk (`cpu::bvh8`) tests together in the
//! eight lanes of a SIMD register. Its leaves are the binary tree's leaves, so both trees
//! hold the same triangles in the same slots.

use glam::Vec3;

use super::BvhNode;

/// Children per node.
pub(crate) const WIDTH: usize = 8;

/// Entries the traversal stack holds; a tree that could need more is not built.
pub(crate) const STACK_SIZE: usize = 128;

/// One node: the children's boxes component by component, and what each child is. Four
/// cache lines, aligned to them: a ray that visits the node loads each line once.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
pub struct Node8 {
    pub(crate) min: [[f32; WIDTH]; 3],
    pub(crate) max: [[f32; WIDTH]; 3],
    /// Inner child: its node index. Leaf child: its first triangle slot.
    pub(crate) first: [u32; WIDTH],
    /// 0 for an inner child, else the leaf's triangle count.
    pub(crate) count: [u16; WIDTH],
    /// Bit `i` is set when child slot `i` is used.
    pub(crate) used: u32,
}

const _: () = assert!(size_of::<Node8>() == 256);

/// The collapsed tree; `nodes[0]` is the root.
#[derive(Clone, Debug)]
pub struct Bvh8 {
    pub(crate) nodes: Vec<Node8>,
    /// The binary root: its box is tested first, so that a ray that misses the whole tree
    /// costs one slab test.
    pub(crate) root: BvhNode,
}

impl Bvh8 {
    /// Collapses the binary tree `nodes`: each node takes its binary node's two children
    /// and keeps opening the inner child with the largest surface area until it has
    /// eight. `None` when the tree is empty, a single leaf, so deep that the traversal
    /// stack could overflow, or has a leaf of more than `u16::MAX` triangles (the binary
    /// traversal serves then).
    pub fn collapse(nodes: &[BvhNode]) -> Option<Bvh8> {
        if nodes.is_empty() || nodes[0].count > 0 {
            return None;
        }
        let area = |c: u32| {
            let n = &nodes[c as usize];
            let d = Vec3::from(n.aabb_max) - Vec3::from(n.aabb_min);
            d.x * d.y + d.y * d.z + d.z * d.x
        };
        let mut wide = vec![empty_node()];
        let mut deepest = 0;
        // (binary inner node, the wide node it becomes, that node's depth)
        let mut queue = vec![(0u32, 0usize, 1usize)];
        while let Some((binary, slot, depth)) = queue.pop() {
            deepest = deepest.max(depth);
            let root = &nodes[binary as usize];
            let mut children = vec![root.first, root.first + 1];
            while children.len() < WIDTH {
                let widest = (0..children.len())
                    .filter(|&i| nodes[children[i] as usize].count == 0)
                    .max_by(|&a, &b| area(children[a]).total_cmp(&area(children[b])));
                let Some(i) = widest else { break };
                let first = nodes[children[i] as usize].first;
                children[i] = first;
                children.push(first + 1);
            }
            let mut node = empty_node();
            for (i, &c) in children.iter().enumerate() {
                let child = &nodes[c as usize];
                for axis in 0..3 {
                    node.min[axis][i] = child.aabb_min[axis];
                    node.max[axis][i] = child.aabb_max[axis];
                }
                node.used |= 1 << i;
                if child.count > 0 {
                    node.first[i] = child.first;
                    // A leaf too long for the count falls back to the binary traversal.
                    node.count[i] = u16::try_from(child.count).ok()?;
                } else {
                    node.first[i] = wide.len() as u32;
                    queue.push((c, wide.len(), depth + 1));
                    wide.push(empty_node());
                }
            }
            wide[slot] = node;
        }
        // Each level adds at most seven entries to the stack (eight pushed, one popped).
        ((WIDTH - 1) * deepest < STACK_SIZE).then_some(Bvh8 {
            nodes: wide,
            root: nodes[0],
        })
    }

    /// `(first slot, triangle count)` of every leaf, in node order.
    #[cfg(test)]
    pub fn leaves(&self) -> impl Iterator<Item = (u32, u32)> + '_ {
        self.nodes.iter().flat_map(|node| {
            (0..WIDTH)
                .filter(|&i| node.used >> i & 1 == 1 && node.count[i] > 0)
                .map(|i| (node.first[i], u32::from(node.count[i])))
        })
    }
}

fn empty_node() -> Node8 {
    Node8 {
        min: [[0.0; WIDTH]; 3],
        max: [[0.0; WIDTH]; 3],
        first: [0; WIDTH],
        count: [0; WIDTH],
        used: 0,
    }
}
