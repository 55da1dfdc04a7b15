//! The walk of the binary tree, written once for a packet of one ray to [`LANES`] and for
//! either query: each node is visited once for the lanes that entered its box, so
//! coherent rays (shadow rays towards one light, rays from scattered origins) share the
//! node loads, the branches and the box and triangle arithmetic (Wald et al.,
//! "Interactive Rendering with Coherent Ray Tracing", 2001). A single ray is a packet of
//! one, where the scene has no eight-wide tree.

use std::cell::RefCell;

use fearless_simd::{Simd, SimdFrom, f32x8, mask32x8};

use super::packet::{LANES, RayPacket, any, bits};
use super::simd::{self, Level};
use super::traverse::{Hit, Ray};
use crate::abi::GpuTriangle;
use crate::bvh::{BvhNode, MAX_BVH_DEPTH};

/// A node waiting on the traversal stack: the lanes that entered it (one bit each) and
/// the nearest of their entry distances.
#[derive(Clone, Copy)]
pub(super) struct Pending {
    node: u32,
    lanes: u32,
    t_near: f32,
}

/// The nodes a walk of the binary tree has put aside.
pub(super) type Stack = [Pending; MAX_BVH_DEPTH];

thread_local! {
    /// Each thread's stack for [`walk`], kept from packet to packet rather than zeroed
    /// for each. Borrowed outside the SIMD dispatch: a closure called through the
    /// thread-local's accessor would not inherit the dispatched target features.
    pub(super) static STACK: RefCell<Stack> =
        const { RefCell::new([Pending { node: 0, lanes: 0, t_near: 0.0 }; MAX_BVH_DEPTH]) };
}

/// What one walk of the binary tree asks of its query: how far each lane reaches, which
/// lanes still walk, what a leaf's triangles do, and which lanes of a waiting node may
/// still matter. [`walk`] is the one walk of the binary tree, for every query and for
/// packets of one ray to [`LANES`].
trait BinaryQuery<S: Simd> {
    /// Whether the nearer of two entered children is visited first (a closest hit), or
    /// the left one (an any-hit query, which ends at the first triangle).
    const NEAREST_FIRST: bool;

    /// Each lane's limit: a box entered beyond it does not count.
    fn limit(&self) -> f32x8<S>;

    /// The lanes of `lanes` still walking.
    fn open(&self, lanes: mask32x8<S>) -> mask32x8<S>;

    /// Tests the leaf's triangles `first..first + count` against `lanes`; whether the
    /// walk is over.
    fn test_leaf(
        &mut self,
        packet: &RayPacket<S>,
        triangles: &[GpuTriangle],
        leaf: (u32, u32),
        lanes: mask32x8<S>,
    ) -> bool;

    /// The lanes to walk a waiting node with, entered at `t_near` by `lanes`: none where
    /// none of them may still matter.
    fn reachable(&self, lanes: mask32x8<S>, t_near: f32) -> mask32x8<S>;

    /// Told the lanes that enter the root, before the walk.
    fn begin(&mut self, root_lanes: mask32x8<S>);
}

/// The walk of the binary tree for the lanes of `packet` that enter its root: each node
/// visited once for the lanes that entered it.
#[inline(always)]
fn walk<S: Simd, Q: BinaryQuery<S>>(
    packet: &RayPacket<S>,
    (nodes, triangles): (&[BvhNode], &[GpuTriangle]),
    query: &mut Q,
    stack: &mut Stack,
) {
    let simd = packet.simd;
    let (_, root_lanes) = packet.intersect_aabb(&nodes[0], query.limit(), packet.lanes);
    if !any(simd, root_lanes) {
        return;
    }
    query.begin(root_lanes);
    let mut stack_size = 0;
    let mut current = 0u32;
    let mut current_lanes = root_lanes;
    let infinity = simd.splat_f32x8(f32::INFINITY);
    loop {
        let node = &nodes[current as usize];
        let mut descended = false;
        if node.count > 0 {
            let leaf = (node.first, node.count);
            if query.test_leaf(packet, triangles, leaf, current_lanes) {
                return;
            }
        } else {
            let (left, right) = (node.first, node.first + 1);
            let (limit, active) = (query.limit(), query.open(current_lanes));
            let (near_left, lanes_left) =
                packet.intersect_aabb(&nodes[left as usize], limit, active);
            let (near_right, lanes_right) =
                packet.intersect_aabb(&nodes[right as usize], limit, active);
            let (bits_left, bits_right) = (bits(lanes_left), bits(lanes_right));
            if bits_left != 0 || bits_right != 0 {
                descended = true;
                if bits_left == 0 {
                    (current, current_lanes) = (right, lanes_right);
                } else if bits_right == 0 {
                    (current, current_lanes) = (left, lanes_left);
                } else {
                    // Both: the nearer (or the left) first, the other waits with its
                    // entry distance.
                    let nearest = |near, lanes| {
                        simd.reduce_min_f32x8(simd.select_f32x8(lanes, near, infinity))
                    };
                    let (t_left, t_right) = if Q::NEAREST_FIRST {
                        (
                            nearest(near_left, lanes_left),
                            nearest(near_right, lanes_right),
                        )
                    } else {
                        (0.0, 0.0)
                    };
                    let pending = |node, lanes, t_near| Pending {
                        node,
                        lanes,
                        t_near,
                    };
                    if t_left <= t_right {
                        stack[stack_size] = pending(right, bits_right, t_right);
                        (current, current_lanes) = (left, lanes_left);
                    } else {
                        stack[stack_size] = pending(left, bits_left, t_left);
                        (current, current_lanes) = (right, lanes_right);
                    }
                    stack_size += 1;
                }
            }
        }
        if !descended {
            // The next node that one of its lanes may still reach.
            loop {
                if stack_size == 0 {
                    return;
                }
                stack_size -= 1;
                let pending = stack[stack_size];
                let lanes = simd.from_bitmask_mask32x8(pending.lanes as u64);
                let reachable = query.reachable(lanes, pending.t_near);
                if any(simd, reachable) {
                    (current, current_lanes) = (pending.node, reachable);
                    break;
                }
            }
        }
    }
}

/// Each lane's closest hit so far, replaced by each nearer triangle of a node it entered.
struct ClosestHits<'a, S: Simd> {
    simd: S,
    t: f32x8<S>,
    hits: &'a mut [Hit; LANES],
}

impl<S: Simd> BinaryQuery<S> for ClosestHits<'_, S> {
    const NEAREST_FIRST: bool = true;

    #[inline(always)]
    fn limit(&self) -> f32x8<S> {
        self.t
    }

    #[inline(always)]
    fn open(&self, lanes: mask32x8<S>) -> mask32x8<S> {
        lanes
    }

    #[inline(always)]
    fn test_leaf(
        &mut self,
        packet: &RayPacket<S>,
        triangles: &[GpuTriangle],
        (first, count): (u32, u32),
        lanes: mask32x8<S>,
    ) -> bool {
        for i in first..first + count {
            packet.closest_triangle(&triangles[i as usize], i, lanes, &mut self.t, self.hits);
        }
        false
    }

    /// All the node's lanes, where one of them may still find a nearer hit in it.
    #[inline(always)]
    fn reachable(&self, lanes: mask32x8<S>, t_near: f32) -> mask32x8<S> {
        let simd = self.simd;
        let reaching = lanes & simd.simd_ge_f32x8(self.t, simd.splat_f32x8(t_near));
        if any(simd, reaching) { lanes } else { reaching }
    }

    #[inline(always)]
    fn begin(&mut self, _root_lanes: mask32x8<S>) {}
}

/// Which lanes a triangle blocks before their `t_max`: each lane leaves the walk once
/// blocked, and the walk ends when every lane has.
struct Blocked<S: Simd> {
    t_max: f32x8<S>,
    /// Lanes that may still find a blocker.
    open: mask32x8<S>,
    blocked: mask32x8<S>,
}

impl<S: Simd> BinaryQuery<S> for Blocked<S> {
    const NEAREST_FIRST: bool = false;

    #[inline(always)]
    fn limit(&self) -> f32x8<S> {
        self.t_max
    }

    #[inline(always)]
    fn open(&self, lanes: mask32x8<S>) -> mask32x8<S> {
        lanes & self.open
    }

    #[inline(always)]
    fn test_leaf(
        &mut self,
        packet: &RayPacket<S>,
        triangles: &[GpuTriangle],
        (first, count): (u32, u32),
        lanes: mask32x8<S>,
    ) -> bool {
        let simd = packet.simd;
        let mut lanes = lanes;
        for i in first..first + count {
            let (_, _, _, hit) = packet.intersect_triangle(&triangles[i as usize], self.t_max);
            self.blocked |= hit & lanes;
            self.open &= !self.blocked;
            lanes &= self.open;
            if !any(simd, lanes) {
                break;
            }
        }
        !any(simd, self.open)
    }

    #[inline(always)]
    fn reachable(&self, lanes: mask32x8<S>, _t_near: f32) -> mask32x8<S> {
        lanes & self.open
    }

    /// Only the lanes that enter the root may find a blocker.
    #[inline(always)]
    fn begin(&mut self, root_lanes: mask32x8<S>) {
        self.open = root_lanes;
    }
}

/// Closest-hit traversal of the binary BVH for up to [`LANES`] rays walking it as one
/// packet, on the SIMD `level`; `hits[i]` holds ray `i`'s closest hit so far (planes and
/// spheres, or `Hit::none(t_max)`) and is replaced by a nearer triangle.
pub fn traverse_closest(
    level: Level,
    nodes: &[BvhNode],
    triangles: &[GpuTriangle],
    rays: &[Ray],
    hits: &mut [Hit; LANES],
) {
    STACK.with_borrow_mut(|stack| {
        simd::dispatch!(level, s => closest_in(&RayPacket::new(s, rays), nodes, triangles, hits, stack))
    })
}

/// [`traverse_closest`] at the SIMD level of `packet`.
#[inline(always)]
pub(super) fn closest_in<S: Simd>(
    packet: &RayPacket<S>,
    nodes: &[BvhNode],
    triangles: &[GpuTriangle],
    hits: &mut [Hit; LANES],
    stack: &mut Stack,
) {
    if nodes.is_empty() {
        return;
    }
    let mut t_lanes = [0.0; LANES];
    for (t, hit) in t_lanes.iter_mut().zip(hits.iter()) {
        *t = hit.t;
    }
    let simd = packet.simd;
    let t = f32x8::simd_from(simd, t_lanes);
    let mut query = ClosestHits { simd, t, hits };
    walk(packet, (nodes, triangles), &mut query, stack);
}

/// Any-hit traversal of the binary BVH for up to [`LANES`] rays walking it as one packet,
/// on the SIMD `level`: the mask of the rays blocked before their `t_max`. Lanes past
/// `rays.len()` are never traced and their bits stay clear, whatever their `t_max`.
pub fn traverse_any(
    level: Level,
    nodes: &[BvhNode],
    triangles: &[GpuTriangle],
    rays: &[Ray],
    t_max: [f32; LANES],
) -> u32 {
    STACK.with_borrow_mut(|stack| {
        simd::dispatch!(level, s => any_in(&RayPacket::new(s, rays), nodes, triangles, t_max, stack))
    })
}

/// [`traverse_any`] at the SIMD level of `packet`.
#[inline(always)]
fn any_in<S: Simd>(
    packet: &RayPacket<S>,
    nodes: &[BvhNode],
    triangles: &[GpuTriangle],
    t_max: [f32; LANES],
    stack: &mut Stack,
) -> u32 {
    if nodes.is_empty() {
        return 0;
    }
    let simd = packet.simd;
    let mut query = Blocked {
        t_max: f32x8::simd_from(simd, t_max),
        open: packet.lanes,
        blocked: simd.splat_mask32x8(false),
    };
    walk(packet, (nodes, triangles), &mut query, stack);
    bits(query.blocked)
}
