//! The walk of the CPU's eight-wide tree ([`Bvh8`]): a node's eight child boxes tested
//! against one ray in the eight lanes of an `f32x8` (see [`super::simd`]), or against
//! bounds over a packet of camera rays. A ray then visits about a third of the binary
//! tree's levels, and the box tests of a level cost one SIMD sequence instead of four
//! scalar ones; incoherent single rays (reflections, refractions, the bench's random
//! rays) gain most.
//!
//! The per-lane arithmetic is the scalar slab test's, and the leaves are the binary
//! tree's: a ray finds the same closest hit in either tree (where two triangles are hit
//! within rounding of each other, either may be reported).

use std::cell::RefCell;

use fearless_simd::{Simd, SimdBase, SimdFrom, SimdMask, f32x8};
use glam::Vec3;

use super::packet::{LANES, RayPacket, bits, intersect_triangles, slab_test};
use super::simd::{self, Level, axes};
use super::traverse::{Hit, Ray, Shear, intersect_aabb, safe_inverse};
use crate::abi::{GpuTriangle, HitKind};
use crate::bvh::eight::{Bvh8, Node8, STACK_SIZE, WIDTH};

/// A ray broadcast to every lane.
struct WideRay<S: Simd> {
    simd: S,
    origin: [f32x8<S>; 3],
    inv_direction: [f32x8<S>; 3],
    /// The ray's origin, its axes permuted to its shear's.
    sheared_origin: [f32; 3],
    axes: [usize; 3],
    shear: [f32x8<S>; 3],
}

impl<S: Simd> WideRay<S> {
    /// The ray with its `safe_inverse` direction.
    #[inline(always)]
    fn new(simd: S, ray: &Ray, inv: Vec3) -> WideRay<S> {
        let Shear { k, s } = Shear::of(ray.direction);
        WideRay {
            simd,
            origin: axes(|a| simd.splat_f32x8(ray.origin[a])),
            inv_direction: axes(|a| simd.splat_f32x8(inv[a])),
            sheared_origin: k.map(|axis| ray.origin[axis]),
            axes: k,
            shear: s.map(|c| simd.splat_f32x8(c)),
        }
    }

    /// The slab test of the ray against the node's eight boxes, lane by lane as
    /// `traverse::intersect_aabb` does it: each child's entry distance, and the bits of
    /// the used children the ray enters before `t_max`.
    #[inline(always)]
    fn intersect(&self, node: &Node8, t_max: f32) -> (f32x8<S>, u32) {
        let simd = self.simd;
        let (t_near, entered) = slab_test(
            simd,
            (&self.origin, &self.inv_direction),
            axes(|a| f32x8::simd_from(simd, node.min[a])),
            axes(|a| f32x8::simd_from(simd, node.max[a])),
            simd.splat_f32x8(t_max),
        );
        (t_near, bits(entered) & node.used)
    }

    /// The watertight test of the ray against up to eight triangles, one a lane, with
    /// the arithmetic of `traverse::intersect_triangle`: each lane's `(t, u, v)`, and the
    /// bits of the triangles hit at `0 < t < t_max`.
    #[inline(always)]
    fn intersect_triangles(
        &self,
        triangles: &[GpuTriangle],
        t_max: f32,
    ) -> ([f32; WIDTH], [f32; WIDTH], [f32; WIDTH], u32) {
        let simd = self.simd;
        // Vertex `k`, permuted axis `a`, lane `i` at `[k][a][i]`; unused lanes stay
        // degenerate (all three vertices at the origin).
        let mut corners = [[[0.0; WIDTH]; 3]; 3];
        for (i, tri) in triangles.iter().enumerate() {
            for (k, vertex) in [tri.v0, tri.v1, tri.v2].into_iter().enumerate() {
                for (a, &axis) in self.axes.iter().enumerate() {
                    corners[k][a][i] = vertex[axis];
                }
            }
        }
        let triangle = axes(|k| {
            axes(|a| {
                f32x8::simd_from(simd, corners[k][a]) - simd.splat_f32x8(self.sheared_origin[a])
            })
        });
        let (t, u, v, hit) =
            intersect_triangles(simd, &self.shear, triangle, simd.splat_f32x8(t_max));
        let used = (1u32 << triangles.len()) - 1;
        (t.to_array(), u.to_array(), v.to_array(), bits(hit) & used)
    }
}

/// The leaf's triangles `first..first + count` in batches of up to [`WIDTH`], each with
/// its first slot.
#[inline(always)]
fn batches(
    triangles: &[GpuTriangle],
    first: u32,
    count: u32,
) -> impl Iterator<Item = (u32, &[GpuTriangle])> {
    let leaf = &triangles[first as usize..(first + count) as usize];
    (first..).step_by(WIDTH).zip(leaf.chunks(WIDTH))
}

/// What one walk of the tree asks: of which rays (one, or a packet's bounds) a node's
/// children are entered, what a leaf's triangles do to the query (closest hit or any
/// hit), and how far a waiting entry may start and still matter. [`walk`] is the one walk
/// of the eight-wide tree, for every query and kind of ray.
trait Walker<S: Simd> {
    /// Whether a node's entered children are visited nearest first (a closest hit, whose
    /// reach shrinks as it finds nearer triangles), or in slot order (an any-hit query,
    /// which ends at the first triangle).
    const NEAREST_FIRST: bool;

    fn simd(&self) -> S;

    /// The entry distances of `node`'s children and the bits of those entered.
    fn enter(&self, node: &Node8) -> (f32x8<S>, u32);

    /// Tests the leaf's triangles `first..first + count`; whether the walk is over.
    fn test_leaf(&mut self, triangles: &[GpuTriangle], first: u32, count: u32) -> bool;

    /// The farthest entry distance a waiting entry may have and still hold a hit.
    fn reach(&self) -> f32;
}

/// The walk of the eight-wide tree: nodes entered as `walker` says, leaves tested by it.
/// Whether it ended in a leaf (an any-hit query's blocker).
#[inline(always)]
fn walk<S: Simd, W: Walker<S>>(
    walker: &mut W,
    bvh: &Bvh8,
    triangles: &[GpuTriangle],
    stack: &mut Stack,
) -> bool {
    stack.size = 0;
    // The root is an inner node (collapse builds no other).
    let mut current = (0u32, 0u32, 0.0f32);
    loop {
        let (first, count, _) = current;
        if count > 0 {
            if walker.test_leaf(triangles, first, count) {
                return true;
            }
        } else {
            let node = &bvh.nodes[first as usize];
            let (t_near, entered) = walker.enter(node);
            let next = if W::NEAREST_FIRST {
                stack.push_children(walker.simd(), node, t_near, entered)
            } else {
                stack.push_in_slot_order(node, entered)
            };
            if let Some(next) = next {
                current = next;
                continue;
            }
        }
        let next = if W::NEAREST_FIRST {
            // The next entry that may still hold a nearer hit.
            stack.pop_within(walker.reach())
        } else {
            stack.pop()
        };
        match next {
            Some(entry) => current = entry,
            None => return false,
        }
    }
}

/// One ray's closest hit so far, replaced by each nearer triangle.
struct ClosestHit<'a, S: Simd> {
    ray: &'a WideRay<S>,
    hit: &'a mut Hit,
}

impl<S: Simd> Walker<S> for ClosestHit<'_, S> {
    const NEAREST_FIRST: bool = true;

    #[inline(always)]
    fn simd(&self) -> S {
        self.ray.simd
    }

    #[inline(always)]
    fn enter(&self, node: &Node8) -> (f32x8<S>, u32) {
        self.ray.intersect(node, self.hit.t)
    }

    #[inline(always)]
    fn test_leaf(&mut self, triangles: &[GpuTriangle], first: u32, count: u32) -> bool {
        // Eight triangles at a time; the nearest hit of a batch, the first of equals, is
        // the one the scalar loop over the same triangles would keep.
        for (start, batch) in batches(triangles, first, count) {
            let (t, u, v, mut lanes) = self.ray.intersect_triangles(batch, self.hit.t);
            while lanes != 0 {
                let i = lanes.trailing_zeros() as usize;
                lanes &= lanes - 1;
                if t[i] < self.hit.t {
                    *self.hit = Hit {
                        t: t[i],
                        kind: HitKind::Triangle,
                        index: start + i as u32,
                        u: u[i],
                        v: v[i],
                    };
                }
            }
        }
        false
    }

    #[inline(always)]
    fn reach(&self) -> f32 {
        self.hit.t
    }
}

/// Whether a triangle blocks one ray before `t_max`.
struct AnyHit<'a, S: Simd> {
    ray: &'a WideRay<S>,
    t_max: f32,
}

impl<S: Simd> Walker<S> for AnyHit<'_, S> {
    const NEAREST_FIRST: bool = false;

    #[inline(always)]
    fn simd(&self) -> S {
        self.ray.simd
    }

    #[inline(always)]
    fn enter(&self, node: &Node8) -> (f32x8<S>, u32) {
        self.ray.intersect(node, self.t_max)
    }

    #[inline(always)]
    fn test_leaf(&mut self, triangles: &[GpuTriangle], first: u32, count: u32) -> bool {
        for (_, batch) in batches(triangles, first, count) {
            if self.ray.intersect_triangles(batch, self.t_max).3 != 0 {
                return true;
            }
        }
        false
    }

    #[inline(always)]
    fn reach(&self) -> f32 {
        self.t_max
    }
}

/// Closest-hit traversal on the SIMD `level`: the entered children are visited nearest
/// first.
#[inline]
pub fn traverse_closest(
    level: Level,
    bvh: &Bvh8,
    triangles: &[GpuTriangle],
    ray: &Ray,
    hit: &mut Hit,
) {
    let inv_dir = safe_inverse(ray.direction);
    if intersect_aabb(ray.origin, inv_dir, &bvh.root, hit.t) == f32::INFINITY {
        return;
    }
    STACK.with_borrow_mut(|stack| {
        simd::dispatch!(level, s => {
            let ray = WideRay::new(s, ray, inv_dir);
            walk(&mut ClosestHit { ray: &ray, hit }, bvh, triangles, stack)
        })
    });
}

/// Any-hit traversal on the SIMD `level`: stops at the first triangle in `(0, t_max)`.
#[inline]
pub fn traverse_any(
    level: Level,
    bvh: &Bvh8,
    triangles: &[GpuTriangle],
    ray: &Ray,
    t_max: f32,
) -> bool {
    let inv_dir = safe_inverse(ray.direction);
    if intersect_aabb(ray.origin, inv_dir, &bvh.root, t_max) == f32::INFINITY {
        return false;
    }
    STACK.with_borrow_mut(|stack| {
        simd::dispatch!(level, s => {
            let ray = WideRay::new(s, ray, inv_dir);
            walk(&mut AnyHit { ray: &ray, t_max }, bvh, triangles, stack)
        })
    })
}

thread_local! {
    /// Each thread's stack for the single rays' walks, kept from ray to ray: zeroing a
    /// fresh one for each ray costs an incoherent ray a noticeable share of its work.
    static STACK: RefCell<Stack> = const { RefCell::new(Stack::new()) };
}

/// A stack entry: `(inner node, 0, entry distance)` or `(first triangle, count, entry
/// distance)`.
type Entry = (u32, u32, f32);

/// The entries waiting in a closest-hit traversal, nearest on top.
struct Stack {
    entries: [Entry; STACK_SIZE],
    size: usize,
}

impl Stack {
    #[inline(always)]
    const fn new() -> Stack {
        Stack {
            entries: [(0, 0, 0.0); STACK_SIZE],
            size: 0,
        }
    }

    /// Pushes the `entered` children of `node` (entry distances `t_near`) farthest first
    /// and returns the nearest, to be visited next; `None` when none was entered.
    ///
    /// Each child's place is counted rather than found by sorting: below it lie the
    /// entered children farther than it and those as far in a lower slot. That is two
    /// SIMD compares against its distance and a popcount a child, with no branch on the
    /// distances (a sort's are mispredicted about half the time on incoherent rays), and
    /// each entry is written once, in place. The places are distinct only for distances
    /// that compare, which the slab tests guarantee: they enter no child at a NaN.
    ///
    /// Most visits enter one or two children; those take a shorter path with the same
    /// order (docs/performance.md).
    #[inline(always)]
    fn push_children<S: Simd>(
        &mut self,
        simd: S,
        node: &Node8,
        t_near: f32x8<S>,
        entered: u32,
    ) -> Option<Entry> {
        if entered == 0 {
            return None;
        }
        let t = t_near.to_array();
        debug_assert!(
            (0..WIDTH).all(|i| entered >> i & 1 == 0 || !t[i].is_nan()),
            "an entered child at a NaN distance: {t:?}"
        );
        let first = entered.trailing_zeros() as usize;
        let entry = |i: usize| (node.first[i], u32::from(node.count[i]), t[i]);
        let others = entered & (entered - 1);
        if others == 0 {
            // One child, visited next: nothing to push.
            return Some(entry(first));
        }
        if others & (others - 1) == 0 {
            // Two: the nearer is visited next (the higher slot of two as near).
            let second = others.trailing_zeros() as usize;
            let (below, next) = if t[second] <= t[first] {
                (first, second)
            } else {
                (second, first)
            };
            self.entries[self.size] = entry(below);
            self.size += 1;
            return Some(entry(next));
        }
        let mut rest = entered;
        while rest != 0 {
            let i = rest.trailing_zeros() as usize;
            rest &= rest - 1;
            let ti = simd.splat_f32x8(t[i]);
            let farther = bits(simd.simd_gt_f32x8(t_near, ti));
            let as_far_below = bits(simd.simd_eq_f32x8(t_near, ti)) & ((1 << i) - 1);
            let below = ((farther | as_far_below) & entered).count_ones() as usize;
            self.entries[self.size + below] = entry(i);
        }
        self.size += entered.count_ones() as usize - 1;
        Some(self.entries[self.size])
    }

    /// Pushes the `entered` children of `node` in slot order and returns the last, to be
    /// visited next (the others then in falling slot order); `None` when none was entered.
    /// Their entry distances are left out: a walk in slot order never reads them.
    #[inline(always)]
    fn push_in_slot_order(&mut self, node: &Node8, entered: u32) -> Option<Entry> {
        if entered == 0 {
            return None;
        }
        let entry = |i: usize| (node.first[i], u32::from(node.count[i]), 0.0);
        let last = 31 - entered.leading_zeros() as usize;
        let mut rest = entered & !(1 << last);
        while rest != 0 {
            let i = rest.trailing_zeros() as usize;
            rest &= rest - 1;
            self.entries[self.size] = entry(i);
            self.size += 1;
        }
        Some(entry(last))
    }

    /// The entry on top; `None` when the stack is empty.
    #[inline(always)]
    fn pop(&mut self) -> Option<Entry> {
        if self.size == 0 {
            return None;
        }
        self.size -= 1;
        Some(self.entries[self.size])
    }

    /// Pops entries until one whose entry distance is within `reach`; `None` when the
    /// stack runs out.
    #[inline(always)]
    fn pop_within(&mut self, reach: f32) -> Option<Entry> {
        while self.size > 0 {
            self.size -= 1;
            if self.entries[self.size].2 <= reach {
                return Some(self.entries[self.size]);
            }
        }
        None
    }
}

/// Bounds over a packet's rays, per axis, for testing a node's eight boxes against the
/// whole packet in one slab test that enters every box one of the rays enters (and
/// perhaps a few more).
///
/// The rays share each direction component's sign (`coherent`), so the entry plane is a
/// box's min on an axis they travel up and its max on one they travel down. Entry is
/// earliest from the origin nearest that plane and exit latest from the farthest; of the
/// two products with the inverse direction's bounds, the smaller is the entry's lower
/// bound whatever the numerator's sign, and the larger the exit's upper bound. Rounding
/// is monotonic, so the bounds hold for the rounded per-ray slab test too.
struct PacketBounds<S: Simd> {
    /// Per axis: whether the rays travel toward +axis.
    positive: [bool; 3],
    entry_origin: [f32x8<S>; 3],
    exit_origin: [f32x8<S>; 3],
    inv_lo: [f32x8<S>; 3],
    inv_hi: [f32x8<S>; 3],
}

impl<S: Simd> PacketBounds<S> {
    /// The bounds of `packet`'s rays (lanes without a ray repeat the first).
    #[inline(always)]
    fn new(packet: &RayPacket<S>) -> PacketBounds<S> {
        let simd = packet.simd;
        let zero = simd.splat_f32x8(0.0);
        let mut b = PacketBounds {
            positive: [false; 3],
            entry_origin: [zero; 3],
            exit_origin: [zero; 3],
            inv_lo: [zero; 3],
            inv_hi: [zero; 3],
        };
        for axis in 0..3 {
            let lo = simd.reduce_min_f32x8(packet.inv_direction[axis]);
            let hi = simd.reduce_max_f32x8(packet.inv_direction[axis]);
            let o_lo = simd.reduce_min_f32x8(packet.origin[axis]);
            let o_hi = simd.reduce_max_f32x8(packet.origin[axis]);
            b.positive[axis] = lo > 0.0;
            let (entry, exit) = if b.positive[axis] {
                (o_hi, o_lo)
            } else {
                (o_lo, o_hi)
            };
            b.entry_origin[axis] = simd.splat_f32x8(entry);
            b.exit_origin[axis] = simd.splat_f32x8(exit);
            b.inv_lo[axis] = simd.splat_f32x8(lo);
            b.inv_hi[axis] = simd.splat_f32x8(hi);
        }
        b
    }

    /// Each child's entry bound, and the bits of the used children that one of the rays
    /// may enter before `t_max`.
    #[inline(always)]
    fn intersect(&self, simd: S, node: &Node8, t_max: f32) -> (f32x8<S>, u32) {
        let zero = simd.splat_f32x8(0.0);
        let (mut near, mut far) = ([zero; 3], [zero; 3]);
        for axis in 0..3 {
            let (entry_plane, exit_plane) = if self.positive[axis] {
                (node.min[axis], node.max[axis])
            } else {
                (node.max[axis], node.min[axis])
            };
            let e = f32x8::simd_from(simd, entry_plane) - self.entry_origin[axis];
            let x = f32x8::simd_from(simd, exit_plane) - self.exit_origin[axis];
            near[axis] = simd.min_f32x8(e * self.inv_lo[axis], e * self.inv_hi[axis]);
            far[axis] = simd.max_f32x8(x * self.inv_lo[axis], x * self.inv_hi[axis]);
        }
        let t_near = simd.max_f32x8(
            simd.max_f32x8(simd.max_f32x8(near[0], near[1]), near[2]),
            zero,
        );
        let t_far = simd.min_f32x8(
            simd.min_f32x8(simd.min_f32x8(far[0], far[1]), far[2]),
            simd.splat_f32x8(t_max),
        );
        (t_near, bits(simd.simd_le_f32x8(t_near, t_far)) & node.used)
    }
}

/// Whether the packet's origins lie within 1/64 of the tree's extent of each other: then
/// (its rays pointing into one octant) its bounds are tight enough for
/// [`traverse_packet_closest`]. Camera rays qualify: a pinhole camera's share one origin,
/// an orthographic camera's lie a few pixels apart. Rays from scattered points, such as
/// shadow rays from a row's hits, do not, and their bounds would enter most of the tree.
pub fn packet_is_narrow(bvh: &Bvh8, rays: &[Ray]) -> bool {
    let (mut lo, mut hi) = (rays[0].origin, rays[0].origin);
    for ray in &rays[1..] {
        lo = lo.min(ray.origin);
        hi = hi.max(ray.origin);
    }
    let extent = Vec3::from(bvh.root.aabb_max) - Vec3::from(bvh.root.aabb_min);
    (hi - lo).max_element() <= extent.max_element() / 64.0
}

/// Closest-hit traversal of the eight-wide tree for a packet of up to [`LANES`] rays that
/// point into one octant, on the SIMD `level`: a node's eight boxes are tested against
/// the packet's bounds in one SIMD sequence, and a leaf's triangles against the eight
/// rays. `hits[i]` holds ray `i`'s closest hit so far and is replaced by a nearer
/// triangle; the hits past `rays.len()` are left alone.
///
/// Unlike the binary packet traversal, a lane tests every triangle of a leaf the bounds
/// enter, not only those of leaves its own ray enters. Its hits are still its own ray's
/// triangle tests, so it finds the scalar traversal's hit, with one exception: a hit on
/// the face of its leaf's box, where the scalar slab test may round the ray out of the
/// box. The packet then reports that hit, as a loop over every triangle would, and the
/// scalar traversal a farther one.
#[cfg(test)]
pub fn traverse_packet_closest(
    level: Level,
    bvh: &Bvh8,
    triangles: &[GpuTriangle],
    rays: &[Ray],
    hits: &mut [Hit; LANES],
) {
    debug_assert!(
        rays.iter()
            .all(|r| r.direction.is_negative_bitmask() == rays[0].direction.is_negative_bitmask()),
        "the packet's rays point into one octant"
    );
    simd::dispatch!(level, s => packet_closest_in(&RayPacket::new(s, rays), bvh, triangles, hits))
}

#[inline(always)]
pub(super) fn packet_closest_in<S: Simd>(
    packet: &RayPacket<S>,
    bvh: &Bvh8,
    triangles: &[GpuTriangle],
    hits: &mut [Hit; LANES],
) {
    let simd = packet.simd;
    let mut t_lanes = [0.0; LANES];
    for (t, hit) in t_lanes.iter_mut().zip(hits.iter()) {
        *t = hit.t;
    }
    // Lanes without a ray get a limit no hit is below, and no say in the packet's reach.
    let t = f32x8::simd_from(simd, t_lanes);
    let t = simd.select_f32x8(packet.lanes, t, simd.splat_f32x8(f32::NEG_INFINITY));
    let (_, root_lanes) = packet.intersect_aabb(&bvh.root, t, packet.lanes);
    if !root_lanes.any_true() {
        return;
    }
    // The farthest closest hit of the packet's rays: no box beyond it matters.
    let t_packet = simd.reduce_max_f32x8(t);

    let mut walker = PacketClosest {
        packet,
        bounds: PacketBounds::new(packet),
        t,
        t_packet,
        hits,
    };
    // Entries carry entry bounds, not distances.
    walk(&mut walker, bvh, triangles, &mut Stack::new());
}

/// A packet's closest hits so far: each lane's own, and the farthest of them, beyond
/// which no box matters.
struct PacketClosest<'a, S: Simd> {
    packet: &'a RayPacket<S>,
    bounds: PacketBounds<S>,
    t: f32x8<S>,
    t_packet: f32,
    hits: &'a mut [Hit; LANES],
}

impl<S: Simd> Walker<S> for PacketClosest<'_, S> {
    const NEAREST_FIRST: bool = true;

    #[inline(always)]
    fn simd(&self) -> S {
        self.packet.simd
    }

    #[inline(always)]
    fn enter(&self, node: &Node8) -> (f32x8<S>, u32) {
        self.bounds.intersect(self.packet.simd, node, self.t_packet)
    }

    #[inline(always)]
    fn test_leaf(&mut self, triangles: &[GpuTriangle], first: u32, count: u32) -> bool {
        let packet = self.packet;
        for i in first..first + count {
            let triangle = &triangles[i as usize];
            if packet.closest_triangle(triangle, i, packet.lanes, &mut self.t, self.hits) {
                self.t_packet = packet.simd.reduce_max_f32x8(self.t);
            }
        }
        false
    }

    #[inline(always)]
    fn reach(&self) -> f32 {
        self.t_packet
    }
}
