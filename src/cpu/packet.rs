//! Packet traversal: eight rays walk the BVH together, one SIMD lane each (Wald et al.,
//! "Interactive Rendering with Coherent Ray Tracing", 2001). A node is visited once for
//! the whole packet when any of its active lanes enters the node's box, so coherent rays
//! (camera rays, shadow rays towards one light) share the node loads, the branches and the
//! box and triangle arithmetic.
//!
//! Every lane does the arithmetic [`traverse`] does for its ray, in the
//! same order of floating-point operations, and a lane only tests the triangles of boxes
//! it entered itself, so a lane finds the single-ray closest hit. Only the order in which
//! boxes are visited differs, which matters where two triangles are hit within rounding
//! of each other (exact ties, coplanar overlapping faces): then either may be reported,
//! as with any BVH. The renderer forms a pixel's packet the same way whatever the crop,
//! so the image does not depend on how the frame was cut into tiles.

use glam::Vec3;
use wide::{f32x8, i32x8};

use super::traverse::{self, HIT_TRIANGLE, Hit, Ray};
use crate::layout::{GpuBvhNode, GpuTriangle, MAX_BVH_DEPTH};
use crate::prepared::PreparedScene;

/// Rays in a packet.
pub const LANES: usize = 8;

/// Up to [`LANES`] rays, component by component.
pub struct RayPacket {
    origin: [f32x8; 3],
    direction: [f32x8; 3],
    inv_direction: [f32x8; 3],
    /// Lanes that hold a ray (all bits set in the lane).
    lanes: f32x8,
}

impl RayPacket {
    /// The packet of `rays` (at most [`LANES`]); unused lanes repeat the first ray and are
    /// never active.
    pub fn new(rays: &[Ray]) -> RayPacket {
        assert!(
            !rays.is_empty() && rays.len() <= LANES,
            "a packet holds 1 to 8 rays"
        );
        let mut origin = [[0.0; LANES]; 3];
        let mut direction = [[0.0; LANES]; 3];
        for lane in 0..LANES {
            let ray = rays.get(lane).unwrap_or(&rays[0]);
            for axis in 0..3 {
                origin[axis][lane] = ray.origin[axis];
                direction[axis][lane] = ray.direction[axis];
            }
        }
        let origin = origin.map(f32x8::new);
        let direction = direction.map(f32x8::new);
        // `safe_inverse`, lane by lane: a zero component becomes ±1e20.
        let inv_direction = direction.map(|d| {
            let huge = d
                .is_sign_negative()
                .select(f32x8::splat(-1e20), f32x8::splat(1e20));
            d.abs()
                .simd_lt(f32x8::splat(1e-20))
                .select(huge, f32x8::ONE / d)
        });
        let lanes = f32x8::new(std::array::from_fn(|i| {
            f32::from_bits(if i < rays.len() { u32::MAX } else { 0 })
        }));
        RayPacket {
            origin,
            direction,
            inv_direction,
            lanes,
        }
    }

    /// Entry distance of every lane into the box, and the mask of the `active` lanes that
    /// enter it before their `t_max`.
    #[inline(always)]
    fn intersect_aabb(&self, node: &GpuBvhNode, t_max: f32x8, active: f32x8) -> (f32x8, f32x8) {
        let (t_near, entered) = slab_test(
            (&self.origin, &self.inv_direction),
            node.aabb_min.map(f32x8::splat),
            node.aabb_max.map(f32x8::splat),
            t_max,
        );
        (t_near, entered & active)
    }

    /// Möller–Trumbore on every lane, as [`traverse::intersect_triangle`] does it:
    /// `(t, u, v)` and the mask of the lanes that hit the triangle at `0 < t < t_max`.
    #[inline(always)]
    fn intersect_triangle(&self, tri: &GpuTriangle, t_max: f32x8) -> (f32x8, f32x8, f32x8, f32x8) {
        let v0 = Vec3::from(tri.v0);
        let e1 = Vec3::from(tri.v1) - v0;
        let e2 = Vec3::from(tri.v2) - v0;
        let [dx, dy, dz] = self.direction;
        let splat = f32x8::splat;
        // p = d × e2
        let px = dy * splat(e2.z) - splat(e2.y) * dz;
        let py = dz * splat(e2.x) - splat(e2.z) * dx;
        let pz = dx * splat(e2.y) - splat(e2.x) * dy;
        let det = splat(e1.x) * px + splat(e1.y) * py + splat(e1.z) * pz;
        let inv_det = f32x8::ONE / det;
        let sx = self.origin[0] - splat(v0.x);
        let sy = self.origin[1] - splat(v0.y);
        let sz = self.origin[2] - splat(v0.z);
        let u = (sx * px + sy * py + sz * pz) * inv_det;
        // q = s × e1
        let qx = sy * splat(e1.z) - splat(e1.y) * sz;
        let qy = sz * splat(e1.x) - splat(e1.z) * sx;
        let qz = sx * splat(e1.y) - splat(e1.x) * sy;
        let v = (dx * qx + dy * qy + dz * qz) * inv_det;
        let t = (splat(e2.x) * qx + splat(e2.y) * qy + splat(e2.z) * qz) * inv_det;
        let hit = det.simd_ne(f32x8::ZERO)
            & u.simd_ge(f32x8::ZERO)
            & u.simd_le(f32x8::ONE)
            & v.simd_ge(f32x8::ZERO)
            & (u + v).simd_le(f32x8::ONE)
            & t.simd_gt(f32x8::ZERO)
            & t.simd_lt(t_max);
        (t, u, v, hit)
    }
}

/// The slab test of `traverse::intersect_aabb` in eight lanes at once: eight rays against
/// one box (the packets) or one ray against eight boxes (the eight-wide tree). Returns each
/// lane's entry distance and the mask of the lanes that enter their box before `t_max`.
#[inline(always)]
pub(super) fn slab_test(
    (origin, inv_direction): (&[f32x8; 3], &[f32x8; 3]),
    lo: [f32x8; 3],
    hi: [f32x8; 3],
    t_max: f32x8,
) -> (f32x8, f32x8) {
    let slab = |axis: usize| {
        let t0 = (lo[axis] - origin[axis]) * inv_direction[axis];
        let t1 = (hi[axis] - origin[axis]) * inv_direction[axis];
        (t0.fast_min(t1), t0.fast_max(t1))
    };
    let (near_x, far_x) = slab(0);
    let (near_y, far_y) = slab(1);
    let (near_z, far_z) = slab(2);
    let t_near = near_x
        .fast_max(near_y)
        .fast_max(near_z)
        .fast_max(f32x8::ZERO);
    let t_far = far_x.fast_min(far_y).fast_min(far_z).fast_min(t_max);
    (t_near, t_near.simd_le(t_far))
}

/// A node waiting on the traversal stack: the lanes that entered it (one bit each) and
/// the nearest of their entry distances.
#[derive(Clone, Copy, Default)]
struct Pending {
    node: u32,
    lanes: u32,
    t_near: f32,
}

/// The lane mask of `bits`: every bit of lane `i` set where bit `i` is.
#[inline(always)]
fn lane_mask(bits: u32) -> f32x8 {
    const BITS: [i32; LANES] = [1, 2, 4, 8, 16, 32, 64, 128];
    let bit = i32x8::new(BITS);
    bytemuck::cast((i32x8::splat(bits as i32) & bit).simd_eq(bit))
}

/// The smallest lane (no lane is NaN), by pairs: three dependent steps, not seven.
#[inline(always)]
fn min_lane(v: f32x8) -> f32 {
    let a = v.to_array();
    let min = |x: f32, y: f32| if y < x { y } else { x };
    let quad = [
        min(a[0], a[4]),
        min(a[1], a[5]),
        min(a[2], a[6]),
        min(a[3], a[7]),
    ];
    min(min(quad[0], quad[2]), min(quad[1], quad[3]))
}

/// Closest-hit traversal of the packet; `hits[i]` holds lane `i`'s closest hit so far
/// (planes and spheres, or `Hit::none(t_max)`) and is replaced by a nearer triangle.
pub fn traverse_closest(
    nodes: &[GpuBvhNode],
    triangles: &[GpuTriangle],
    packet: &RayPacket,
    hits: &mut [Hit; LANES],
) {
    if nodes.is_empty() {
        return;
    }
    let mut t = f32x8::new(hits.map(|h| h.t));
    let (_, root_lanes) = packet.intersect_aabb(&nodes[0], t, packet.lanes);
    if root_lanes.none() {
        return;
    }
    let mut stack = [Pending::default(); MAX_BVH_DEPTH];
    let mut stack_size = 0;
    let mut current = Pending {
        node: 0,
        lanes: root_lanes.to_bitmask(),
        t_near: 0.0,
    };
    let mut current_lanes = root_lanes;
    loop {
        let node = &nodes[current.node as usize];
        let mut descended = false;
        if node.count > 0 {
            for i in node.first..node.first + node.count {
                let (tt, u, v, hit) = packet.intersect_triangle(&triangles[i as usize], t);
                let hit = hit & current_lanes;
                let mut lanes = hit.to_bitmask();
                if lanes != 0 {
                    t = hit.select(tt, t);
                    let (tt, u, v) = (tt.to_array(), u.to_array(), v.to_array());
                    while lanes != 0 {
                        let lane = lanes.trailing_zeros() as usize;
                        lanes &= lanes - 1;
                        hits[lane] = Hit {
                            t: tt[lane],
                            kind: HIT_TRIANGLE,
                            index: i,
                            u: u[lane],
                            v: v[lane],
                        };
                    }
                }
            }
        } else {
            let (left, right) = (node.first, node.first + 1);
            let (near_left, lanes_left) =
                packet.intersect_aabb(&nodes[left as usize], t, current_lanes);
            let (near_right, lanes_right) =
                packet.intersect_aabb(&nodes[right as usize], t, current_lanes);
            let (bits_left, bits_right) = (lanes_left.to_bitmask(), lanes_right.to_bitmask());
            if bits_left != 0 || bits_right != 0 {
                descended = true;
                let pending = |node, bits, t_near| Pending {
                    node,
                    lanes: bits,
                    t_near,
                };
                if bits_left == 0 {
                    (current, current_lanes) = (pending(right, bits_right, 0.0), lanes_right);
                } else if bits_right == 0 {
                    (current, current_lanes) = (pending(left, bits_left, 0.0), lanes_left);
                } else {
                    // Both: the nearer entry first, the other waits with its entry distance.
                    let t_left =
                        min_lane(lanes_left.select(near_left, f32x8::splat(f32::INFINITY)));
                    let t_right =
                        min_lane(lanes_right.select(near_right, f32x8::splat(f32::INFINITY)));
                    if t_left <= t_right {
                        stack[stack_size] = pending(right, bits_right, t_right);
                        (current, current_lanes) = (pending(left, bits_left, t_left), lanes_left);
                    } else {
                        stack[stack_size] = pending(left, bits_left, t_left);
                        (current, current_lanes) =
                            (pending(right, bits_right, t_right), lanes_right);
                    }
                    stack_size += 1;
                }
            }
        }
        if !descended {
            // The next node that one of its lanes may still reach before its closest hit.
            loop {
                if stack_size == 0 {
                    return;
                }
                stack_size -= 1;
                let pending = stack[stack_size];
                let lanes = lane_mask(pending.lanes);
                if (lanes & t.simd_ge(f32x8::splat(pending.t_near))).any() {
                    (current, current_lanes) = (pending, lanes);
                    break;
                }
            }
        }
    }
}

/// Any-hit traversal of the packet: the mask of the lanes blocked before their `t_max`.
pub fn traverse_any(
    nodes: &[GpuBvhNode],
    triangles: &[GpuTriangle],
    packet: &RayPacket,
    t_max: [f32; LANES],
) -> u32 {
    if nodes.is_empty() {
        return 0;
    }
    let t = f32x8::new(t_max);
    let (_, root_lanes) = packet.intersect_aabb(&nodes[0], t, packet.lanes);
    if root_lanes.none() {
        return 0;
    }
    // Lanes that may still find a blocker, and lanes that have found one.
    let mut open = root_lanes;
    let mut blocked = f32x8::ZERO;
    let mut stack = [(0u32, 0u32); MAX_BVH_DEPTH];
    let mut stack_size = 0;
    let (mut current, mut lanes) = (0u32, root_lanes);
    loop {
        let node = &nodes[current as usize];
        let mut descended = false;
        if node.count > 0 {
            for i in node.first..node.first + node.count {
                let (_, _, _, hit) = packet.intersect_triangle(&triangles[i as usize], t);
                blocked |= hit & lanes;
                open &= !blocked;
                lanes &= open;
                if lanes.none() {
                    break;
                }
            }
            if open.none() {
                break;
            }
        } else {
            let active = lanes & open;
            let (_, left) = packet.intersect_aabb(&nodes[node.first as usize], t, active);
            let (_, right) = packet.intersect_aabb(&nodes[node.first as usize + 1], t, active);
            if left.any() || right.any() {
                descended = true;
                if left.none() {
                    (current, lanes) = (node.first + 1, right);
                } else {
                    if right.any() {
                        stack[stack_size] = (node.first + 1, right.to_bitmask());
                        stack_size += 1;
                    }
                    (current, lanes) = (node.first, left);
                }
            }
        }
        if !descended {
            loop {
                if stack_size == 0 {
                    return blocked.to_bitmask();
                }
                stack_size -= 1;
                let (node, node_lanes) = stack[stack_size];
                let node_lanes = lane_mask(node_lanes) & open;
                if node_lanes.any() {
                    (current, lanes) = (node, node_lanes);
                    break;
                }
            }
        }
    }
    blocked.to_bitmask()
}

/// Whether the rays point into the same octant: then they tend to cross the same boxes in
/// the same order and a packet pays. Rays in scattered directions are faster one by one.
fn coherent(rays: &[Ray]) -> bool {
    let octant = |d: Vec3| d.is_negative_bitmask();
    let first = octant(rays[0].direction);
    rays.iter().all(|r| octant(r.direction) == first)
}

/// [`traverse::closest_hit`] for up to [`LANES`] rays at once:
/// the closest hit of `rays[i]` before `t_max[i]` is `hits[i]`. Coherent rays walk the BVH
/// as a packet, others one by one.
pub fn closest_hit(scene: &PreparedScene, rays: &[Ray], t_max: &[f32]) -> [Hit; LANES] {
    let mut hits = [Hit::none(f32::INFINITY); LANES];
    if rays.is_empty() {
        return hits;
    }
    let analytic = !scene.planes.is_empty() || !scene.spheres.is_empty();
    for (i, ray) in rays.iter().enumerate() {
        hits[i].t = t_max[i];
        if analytic {
            hits[i] = traverse::closest_analytic(scene, ray, t_max[i]);
        }
    }
    if scene.nodes.is_empty() {
        return hits;
    }
    if coherent(rays) {
        let packet = RayPacket::new(rays);
        traverse_closest(&scene.nodes, &scene.triangles, &packet, &mut hits);
    } else {
        for (ray, hit) in rays.iter().zip(&mut hits) {
            traverse::closest_triangle(scene, ray, hit);
        }
    }
    hits
}

/// [`traverse::any_hit`] for up to [`LANES`] rays at once: bit
/// `i` is set when something blocks `rays[i]` before `t_max[i]`. Coherent rays walk the
/// BVH as a packet, others one by one.
pub fn any_hit(scene: &PreparedScene, rays: &[Ray], t_max: &[f32]) -> u32 {
    let mut blocked = 0;
    let mut limits = [-1.0; LANES];
    for (i, ray) in rays.iter().enumerate() {
        if traverse::any_analytic(scene, ray, t_max[i]) {
            // A lane already blocked needs no traversal: its limit stays below zero.
            blocked |= 1 << i;
        } else {
            limits[i] = t_max[i];
        }
    }
    if scene.nodes.is_empty() || blocked == (1 << rays.len()) - 1 {
        return blocked;
    }
    if coherent(rays) {
        let packet = RayPacket::new(rays);
        blocked | traverse_any(&scene.nodes, &scene.triangles, &packet, limits)
    } else {
        for (i, ray) in rays.iter().enumerate() {
            if blocked >> i & 1 == 0 && traverse::any_triangle(scene, ray, limits[i]) {
                blocked |= 1 << i;
            }
        }
        blocked
    }
}
