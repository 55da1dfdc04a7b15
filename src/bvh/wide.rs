//! The GPU's compressed eight-wide tree ([`GpuWideNode`]) collapsed from a binary BVH of
//! one triangle a leaf, by the cost-optimal merge of Ylitie et al. 2017 ("Efficient
//! incoherent ray traversal on GPUs through compressed wide BVHs", section 4.1).
//!
//! It makes the same tree as obvhs's `bvh2_to_cwbvh`, node for node and bit for bit
//! (`bvh/tests.rs` holds the two to each other), in less time and memory
//! (docs/performance.md): each binary node's decisions take one eight-byte word instead of
//! 56 bytes, the costs live only on a stack while their subtree is open, the children's
//! slots are assigned by masked minima instead of nested scans, and disjoint subtrees are
//! decided and built on rayon's threads.

use std::sync::atomic::{AtomicU64, Ordering};

use glam::{Vec3A, vec3a};
use obvhs::bvh2::Bvh2;
use rayon::prelude::*;

use crate::abi::GpuWideNode;

use super::WideBvh;

/// Children of a wide node.
const WIDTH: usize = 8;

/// The cost of a triangle test relative to a node visit (obvhs's and the paper's
/// weighting).
const PRIMITIVE_COST: f32 = 0.3;

/// Steps of the quantised child grid on each axis.
const GRID_STEPS: f32 = 255.0;

/// What a binary node becomes when it is given `i + 1` slots of a wide node, packed in a
/// byte: the kind in bits 6 and 7, and the slot counts less one of its left (bits 3 to
/// 5) and right child (bits 0 to 2). For a split, those are the slots it hands on; for
/// one slot (`i = 0`) of either kind, how its children would share the eight slots of a
/// wide node of its own, which the root uses even where it would be a leaf.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Decision(u8);

impl Decision {
    /// The subtree's triangles form one leaf child.
    const LEAF: u8 = 0;
    /// The node is one inner child: a wide node of its own.
    const INNER: u8 = 1;
    /// The node's slots are split between its two children.
    const SPLIT: u8 = 2;

    fn new(kind: u8, left: usize, right: usize) -> Decision {
        debug_assert!(left < 7 && right < 7);
        Decision(kind << 6 | (left as u8) << 3 | right as u8)
    }

    fn kind(self) -> u8 {
        self.0 >> 6
    }

    fn left(self) -> usize {
        usize::from(self.0 >> 3 & 7)
    }

    fn right(self) -> usize {
        usize::from(self.0 & 7)
    }
}

/// Binary levels whose two subtrees are decided in parallel (up to 256 tasks).
const PARALLEL_DECIDE_LEVELS: u32 = 8;

/// Wide levels whose inner children's subtrees are built in parallel (up to eight tasks).
/// Each task's arrays stay in its thread's allocator after the build, so more levels
/// raise the peak memory, for no time gained.
const PARALLEL_BUILD_LEVELS: u32 = 1;

/// Collapses `bvh` (leaves of one primitive each) into the GPU's wide tree, whose leaf
/// children hold at most `max_leaf` (at most 3) triangles. Disjoint subtrees are decided
/// and built on rayon's threads.
///
/// # Panics
///
/// Where `max_leaf` exceeds 3 or a leaf of `bvh` holds more than one primitive (the
/// unary counts of the wide leaves would overflow).
pub fn collapse(bvh: &Bvh2, max_leaf: u32) -> WideBvh {
    collapse_with(bvh, max_leaf, PARALLEL_DECIDE_LEVELS, PARALLEL_BUILD_LEVELS)
}

/// [`collapse`] with the given numbers of levels decided and built in parallel (for the
/// tests, which require the same tree from any).
#[doc(hidden)]
pub fn collapse_with(bvh: &Bvh2, max_leaf: u32, decide_levels: u32, build_levels: u32) -> WideBvh {
    assert!(max_leaf <= 3, "a wide leaf holds at most three triangles");
    if bvh.nodes.is_empty() {
        return WideBvh::default();
    }
    let decisions = Decisions::new(bvh.nodes.len());
    decide(bvh, max_leaf, 0, decide_levels, &decisions);
    let tree = build(bvh, &decisions, 0, build_levels);
    WideBvh {
        nodes: tree.nodes,
        primitive_order: tree.primitives,
        depth: tree.depth,
    }
}

/// Each binary node's decisions for one to seven slots, a byte each in one word, which
/// the threads deciding disjoint subtrees write without locks. A leaf's are all zero
/// ([`Decision::LEAF`]), which is how the table starts.
struct Decisions(Vec<AtomicU64>);

impl Decisions {
    fn new(nodes: usize) -> Decisions {
        Decisions((0..nodes).map(|_| AtomicU64::new(0)).collect())
    }

    fn set(&self, index: u32, decisions: [Decision; 7]) {
        let mut bytes = [0; 8];
        for (byte, decision) in bytes.iter_mut().zip(decisions) {
            *byte = decision.0;
        }
        self.0[index as usize].store(u64::from_le_bytes(bytes), Ordering::Relaxed);
    }

    /// The decision of node `index` given `slots + 1` slots.
    fn get(&self, index: u32, slots: usize) -> Decision {
        Decision((self.0[index as usize].load(Ordering::Relaxed) >> (8 * slots)) as u8)
    }
}

/// Decides the subtree under `index` (its top `parallel_levels` levels with each side on
/// its own task) and returns its costs for one to seven slots and its primitive count.
fn decide(
    bvh: &Bvh2,
    max_leaf: u32,
    index: u32,
    parallel_levels: u32,
    decisions: &Decisions,
) -> ([f32; 7], u32) {
    let node = &bvh.nodes[index as usize];
    if parallel_levels == 0 || node.is_leaf() {
        return decide_here(bvh, max_leaf, index, decisions);
    }
    let (left, right) = rayon::join(
        || {
            decide(
                bvh,
                max_leaf,
                node.first_index,
                parallel_levels - 1,
                decisions,
            )
        },
        || {
            decide(
                bvh,
                max_leaf,
                node.first_index + 1,
                parallel_levels - 1,
                decisions,
            )
        },
    );
    merge(bvh, max_leaf, index, left, right, decisions)
}

/// [`decide`] on one thread, bottom-up without recursion.
fn decide_here(bvh: &Bvh2, max_leaf: u32, root: u32, decisions: &Decisions) -> ([f32; 7], u32) {
    // Nodes still to visit (with whether their children are done), and the costs and
    // primitive counts of finished subtrees whose parent is not.
    let mut todo = vec![(root, false)];
    let mut done: Vec<([f32; 7], u32)> = Vec::new();
    while let Some((index, children_done)) = todo.pop() {
        let node = &bvh.nodes[index as usize];
        if node.is_leaf() {
            assert_eq!(node.prim_count, 1, "the wide collapse takes single leaves");
            let count = node.prim_count;
            let cost = node.aabb().half_area() * count as f32 * PRIMITIVE_COST;
            done.push(([cost; 7], count));
        } else if !children_done {
            todo.push((index, true));
            todo.push((node.first_index + 1, false));
            todo.push((node.first_index, false));
        } else {
            let right = done.pop().expect("right subtree done");
            let left = done.pop().expect("left subtree done");
            done.push(merge(bvh, max_leaf, index, left, right, decisions));
        }
    }
    done.pop().expect("the root is done")
}

/// The dynamic program's step at inner node `index` from its children's costs and
/// primitive counts: records its decisions, returns its own costs and count.
fn merge(
    bvh: &Bvh2,
    max_leaf: u32,
    index: u32,
    (left, left_count): ([f32; 7], u32),
    (right, right_count): ([f32; 7], u32),
    decisions: &Decisions,
) -> ([f32; 7], u32) {
    let half_area = bvh.nodes[index as usize].aabb().half_area();
    let count = left_count + right_count;
    let mut cost = [0.0; 7];
    let mut mine = [Decision(0); 7];

    // One slot: a leaf, or an inner node whose eight slots its children share.
    let as_leaf = if count <= max_leaf {
        count as f32 * half_area * PRIMITIVE_COST
    } else {
        f32::INFINITY
    };
    let (mut shared, mut split) = (f32::INFINITY, (0, 0));
    for k in 0..7 {
        let c = left[k] + right[6 - k];
        if c < shared {
            shared = c;
            split = (k, 6 - k);
        }
    }
    let as_inner = shared + half_area;
    let kind = if as_leaf < as_inner {
        cost[0] = as_leaf;
        Decision::LEAF
    } else {
        cost[0] = as_inner;
        Decision::INNER
    };
    mine[0] = Decision::new(kind, split.0, split.1);

    // Two to seven slots: as with one fewer, or split between the children.
    for i in 1..7 {
        cost[i] = cost[i - 1];
        mine[i] = mine[i - 1];
        for k in 0..i {
            let c = left[k] + right[i - k - 1];
            if c < cost[i] {
                cost[i] = c;
                mine[i] = Decision::new(Decision::SPLIT, k, i - k - 1);
            }
        }
    }
    decisions.set(index, mine);
    (cost, count)
}

/// The wide subtree standing for a binary node, numbered from 0 (its root) and its
/// triangle slots from 0: nodes depth first, each node's inner children contiguous in
/// slot order, and each node's leaf triangles in slot order, as obvhs orders them.
struct Subtree {
    nodes: Vec<GpuWideNode>,
    primitives: Vec<u32>,
    depth: u32,
}

/// Builds the wide subtree for binary node `index`, the inner children of its top
/// `parallel_levels` levels each on its own task, put together in the one-thread order.
fn build(bvh: &Bvh2, decisions: &Decisions, index: u32, parallel_levels: u32) -> Subtree {
    if parallel_levels == 0 {
        return build_here(bvh, decisions, index);
    }
    let mut primitives = Vec::new();
    let (root, inner) = fill(bvh, decisions, index, 1, &mut primitives);
    let below: Vec<Subtree> = inner
        .par_iter()
        .map(|&child| build(bvh, decisions, child, parallel_levels - 1))
        .collect();

    // The children's roots follow the root, then each child's descendants in turn; a
    // child's node and slot numbers shift by where its own part begins.
    let mut nodes = Vec::with_capacity(1 + below.iter().map(|s| s.nodes.len()).sum::<usize>());
    nodes.push(root);
    let mut shifts = Vec::with_capacity(below.len());
    let mut descendants = (1 + below.len()) as u32;
    let mut slots = primitives.len() as u32;
    for subtree in &below {
        shifts.push((descendants - 1, slots));
        descendants += subtree.nodes.len() as u32 - 1;
        slots += subtree.primitives.len() as u32;
    }
    let shifted = |node: &GpuWideNode, (node_shift, slot_shift): (u32, u32)| GpuWideNode {
        child_base: node.child_base + node_shift,
        primitive_base: node.primitive_base + slot_shift,
        ..*node
    };
    for (subtree, &shift) in below.iter().zip(&shifts) {
        nodes.push(shifted(&subtree.nodes[0], shift));
    }
    primitives.reserve_exact(below.iter().map(|s| s.primitives.len()).sum());
    for (subtree, &shift) in below.iter().zip(&shifts) {
        nodes.extend(subtree.nodes[1..].iter().map(|node| shifted(node, shift)));
        primitives.extend_from_slice(&subtree.primitives);
    }
    Subtree {
        nodes,
        primitives,
        depth: 1 + below.iter().map(|s| s.depth).max().unwrap_or(0),
    }
}

/// [`build`] on one thread, without recursion.
fn build_here(bvh: &Bvh2, decisions: &Decisions, root: u32) -> Subtree {
    let mut nodes = vec![GpuWideNode::default()];
    let mut primitives = Vec::new();
    let mut depth = 0;
    // Wide nodes to fill: their index, the binary node they stand for, and their depth.
    let mut todo = vec![(0u32, root, 1u32)];
    while let Some((wide_index, binary_index, level)) = todo.pop() {
        depth = depth.max(level);
        let first_inner = nodes.len();
        let (node, inner) = fill(
            bvh,
            decisions,
            binary_index,
            first_inner as u32,
            &mut primitives,
        );
        nodes.resize(first_inner + inner.len(), GpuWideNode::default());
        nodes[wide_index as usize] = node;
        for (k, &child) in inner.iter().enumerate().rev() {
            todo.push(((first_inner + k) as u32, child, level + 1));
        }
    }
    Subtree {
        nodes,
        primitives,
        depth,
    }
}

/// The wide node standing for binary node `index`, its inner children at `child_base`
/// on: its grid, its children's slots and quantised boxes, and its leaf children's
/// triangles appended to `primitives`. Returns it with its inner children, in slot
/// order.
fn fill(
    bvh: &Bvh2,
    decisions: &Decisions,
    index: u32,
    child_base: u32,
    primitives: &mut Vec<u32>,
) -> (GpuWideNode, Vec<u32>) {
    let aabb = bvh.nodes[index as usize].aabb();
    let children = order(bvh, aabb.center(), &gather(bvh, decisions, index));

    let p = aabb.min;
    let e = ((aabb.max - aabb.min).max(Vec3A::splat(1e-20)) * (1.0 / GRID_STEPS))
        .log2()
        .ceil()
        .exp2();
    let rcp_e = 1.0 / e;
    let mut node = GpuWideNode {
        p: p.into(),
        e_imask: [exponent(e.x), exponent(e.y), exponent(e.z), 0],
        child_base,
        primitive_base: primitives.len() as u32,
        ..GpuWideNode::default()
    };
    let mut inner = Vec::with_capacity(WIDTH);
    let mut triangles = 0u8;
    for (slot, &child) in children.iter().enumerate() {
        let Some(child) = child else { continue };
        let child_aabb = bvh.nodes[child as usize].aabb();
        let lo = ((child_aabb.min - p) * rcp_e)
            .floor()
            .clamp(Vec3A::ZERO, Vec3A::splat(GRID_STEPS));
        let hi = ((child_aabb.max - p) * rcp_e)
            .ceil()
            .clamp(Vec3A::ZERO, Vec3A::splat(GRID_STEPS));
        node.min_x[slot] = lo.x as u8;
        node.min_y[slot] = lo.y as u8;
        node.min_z[slot] = lo.z as u8;
        node.max_x[slot] = hi.x as u8;
        node.max_y[slot] = hi.y as u8;
        node.max_z[slot] = hi.z as u8;
        if decisions.get(child, 0).kind() == Decision::LEAF {
            let count = leaf_triangles(bvh, child, primitives);
            debug_assert!((1..=3).contains(&count));
            node.meta[slot] = triangles | ((1 << count) - 1) << 5;
            triangles += count;
        } else {
            node.e_imask[3] |= 1 << slot;
            node.meta[slot] = 0b0011_1000 | slot as u8;
            inner.push(child);
        }
    }
    (node, inner)
}

/// The biased exponent of a power of two.
fn exponent(power_of_two: f32) -> u8 {
    let bits = power_of_two.to_bits();
    debug_assert_eq!(bits & 0x807f_ffff, 0, "{power_of_two} is a power of two");
    (bits >> 23) as u8
}

/// The binary nodes that become the children of the wide node standing for
/// `binary_index`: its subtree cut where the decisions stop splitting, left to right.
fn gather(bvh: &Bvh2, decisions: &Decisions, binary_index: u32) -> Vec<u32> {
    let mut children = Vec::with_capacity(WIDTH);
    if bvh.nodes[binary_index as usize].is_leaf() {
        children.push(binary_index);
    } else {
        split(bvh, decisions, binary_index, 0, &mut children);
    }
    children
}

/// Appends the children that the inner binary node `index`, given `slots + 1` slots (or
/// as a wide node of its own with `slots` 0), hands on, left to right. Each level down
/// has fewer slots, so the recursion is at most seven deep.
fn split(bvh: &Bvh2, decisions: &Decisions, index: u32, slots: usize, out: &mut Vec<u32>) {
    let decision = decisions.get(index, slots);
    let first = bvh.nodes[index as usize].first_index;
    for (child, child_slots) in [(first, decision.left()), (first + 1, decision.right())] {
        if decisions.get(child, child_slots).kind() == Decision::SPLIT {
            split(bvh, decisions, child, child_slots, out);
        } else {
            out.push(child);
        }
    }
}

/// The slot of each child, so that the traversal's octant order visits nearer children
/// first, as the greedy assignment of obvhs's `order_children` gives it: repeatedly the cheapest pair of
/// a child without a slot and a free slot, the cost being the child's centre along the
/// slot's octant direction, and of equal pairs the first by child, then slot. Taken pairs
/// are masked with infinity, so each round is a branch-free minimum over the table.
fn order(bvh: &Bvh2, parent_center: Vec3A, children: &[u32]) -> [Option<u32>; WIDTH] {
    let mut cost = [[f32::INFINITY; WIDTH]; WIDTH];
    for (row, &child) in cost.iter_mut().zip(children) {
        let v = bvh.nodes[child as usize].aabb().center() - parent_center;
        for (s, cost) in row.iter_mut().enumerate() {
            *cost = octant_direction(s).dot(v);
        }
    }
    let mut slots = [None; WIDTH];
    for _ in 0..children.len() {
        let mut lanes = [f32::INFINITY; WIDTH];
        for row in &cost {
            for (lane, &cost) in lanes.iter_mut().zip(row) {
                *lane = lane.min(cost);
            }
        }
        let cheapest = lanes.into_iter().fold(f32::INFINITY, f32::min);
        let first = cost.as_flattened().iter().position(|&c| c == cheapest);
        let Some(first) = first.filter(|_| cheapest < f32::MAX) else {
            // Only where the costs overflow (coordinates beyond about 1e38, where obvhs
            // panics): the remaining children take the free slots.
            let placed: Vec<u32> = slots.iter().flatten().copied().collect();
            let mut rest = children.iter().filter(|c| !placed.contains(c));
            for slot in slots.iter_mut().filter(|s| s.is_none()) {
                *slot = rest.next().copied();
            }
            break;
        };
        let (c, s) = (first / WIDTH, first % WIDTH);
        slots[s] = Some(children[c]);
        cost[c] = [f32::INFINITY; WIDTH];
        for row in &mut cost {
            row[s] = f32::INFINITY;
        }
    }
    slots
}

/// The direction a slot stands for: bit 2 of the slot flips x, bit 1 y, bit 0 z.
fn octant_direction(slot: usize) -> Vec3A {
    let sign = |bit: usize| if slot & bit != 0 { -1.0 } else { 1.0 };
    vec3a(sign(0b100), sign(0b010), sign(0b001))
}

/// Appends the input triangles of the binary subtree under `index` (a leaf child's, so
/// of at most three triangles) to `order`, left to right, and returns how many.
fn leaf_triangles(bvh: &Bvh2, index: u32, order: &mut Vec<u32>) -> u8 {
    let node = &bvh.nodes[index as usize];
    if node.is_leaf() {
        let first = node.first_index as usize;
        order.extend_from_slice(&bvh.primitive_indices[first..first + node.prim_count as usize]);
        node.prim_count as u8
    } else {
        leaf_triangles(bvh, node.first_index, order)
            + leaf_triangles(bvh, node.first_index + 1, order)
    }
}
