//! Packets: up to eight rays in the SIMD lanes of the processor, and the queries of a
//! packet (`closest_hit`, `any_hit`), which send coherent rays through a tree together
//! (the binary tree's walk in `binary`, the eight-wide one's in `bvh8`) and scattered
//! ones through it one by one.
//!
//! Every lane does the arithmetic [`traverse`] does for its ray, in the
//! same order of floating-point operations. On the binary tree a lane only tests the
//! triangles of boxes it entered itself, so it finds the single-ray closest hit. Camera
//! packets, whose origins are close, walk the eight-wide tree instead
//! (`bvh8::traverse_packet_closest`), where bounds over the whole packet decide which
//! boxes are entered and a lane tests the triangles of every leaf entered: it finds the
//! single-ray hit too, except for a hit on the face of its leaf's box, where the single
//! ray's slab test may round the ray out of the box (the packet then finds that hit, as
//! a loop over every triangle would). Beyond that, only the order in which boxes are
//! visited differs, which matters where two triangles are hit within rounding
//! of each other (exact ties, coplanar overlapping faces): then either may be reported,
//! as with any BVH. The renderer forms a pixel's packet the same way whatever the crop,
//! so the image does not depend on how the frame was cut into tiles.

use fearless_simd::{Simd, SimdBase, SimdFrom, SimdMask, f32x8, mask32x8};
use glam::Vec3;

use super::simd::{self, Level, axes};
use super::traverse::{self, Hit, Ray, Shear};
use super::{binary, bvh8};
use crate::abi::GpuTriangle;
use crate::abi::{HitKind, SLAB_FAR_SCALE};
use crate::bvh::BvhNode;
use crate::prepare::PreparedScene;

/// Rays in a packet.
pub const LANES: usize = 8;

/// Up to [`LANES`] rays, component by component, in the registers of the SIMD level `S`.
pub(super) struct RayPacket<S: Simd> {
    pub(super) simd: S,
    pub(super) origin: [f32x8<S>; 3],
    pub(super) direction: [f32x8<S>; 3],
    pub(super) inv_direction: [f32x8<S>; 3],
    /// Each lane's `Shear::s`.
    shear: [f32x8<S>; 3],
    /// The lanes' `Shear::k`: one permutation for all (coherent rays), or per lane.
    axes: PacketAxes<S>,
    /// Lanes that hold a ray.
    pub(super) lanes: mask32x8<S>,
}

/// How the lanes of a packet permute a triangle's axes for the watertight test.
enum PacketAxes<S: Simd> {
    /// Every lane's `Shear::k` is this; the lanes' origins permuted to it.
    Shared([usize; 3], [f32x8<S>; 3]),
    /// Lane by lane: for each of the three permuted axes, the lanes whose axis is x and
    /// those whose axis is y (the others' is z).
    PerLane([[mask32x8<S>; 2]; 3]),
}

impl<S: Simd> RayPacket<S> {
    /// The packet of `rays` (1 to [`LANES`]); unused lanes repeat the first ray and are
    /// never active.
    #[inline(always)]
    pub(super) fn new(simd: S, rays: &[Ray]) -> RayPacket<S> {
        assert!(
            !rays.is_empty() && rays.len() <= LANES,
            "a packet holds 1 to 8 rays"
        );
        let mut origin = [[0.0; LANES]; 3];
        let mut direction = [[0.0; LANES]; 3];
        let mut inv_direction = [[0.0; LANES]; 3];
        let mut shear = [[0.0; LANES]; 3];
        let mut is_axis = [[[-1i32; LANES]; 2]; 3];
        let first_axes = Shear::of(rays[0].direction).k;
        let mut shared = true;
        for lane in 0..LANES {
            let ray = rays.get(lane).unwrap_or(&rays[0]);
            let inv = traverse::safe_inverse(ray.direction);
            let Shear { k, s } = Shear::of(ray.direction);
            shared &= k == first_axes;
            for axis in 0..3 {
                origin[axis][lane] = ray.origin[axis];
                direction[axis][lane] = ray.direction[axis];
                inv_direction[axis][lane] = inv[axis];
                shear[axis][lane] = s[axis];
                for (which, flags) in is_axis[axis].iter_mut().enumerate() {
                    flags[lane] = if k[axis] == which { -1 } else { 0 };
                }
            }
        }
        let axes_of = if shared {
            let k = first_axes;
            PacketAxes::Shared(k, axes(|a| f32x8::simd_from(simd, origin[k[a]])))
        } else {
            PacketAxes::PerLane(axes(|a| {
                [0, 1].map(|which| mask32x8::simd_from(simd, is_axis[a][which]))
            }))
        };
        let lanes = (1u64 << rays.len()) - 1;
        RayPacket {
            simd,
            origin: axes(|a| f32x8::simd_from(simd, origin[a])),
            direction: axes(|a| f32x8::simd_from(simd, direction[a])),
            inv_direction: axes(|a| f32x8::simd_from(simd, inv_direction[a])),
            shear: axes(|a| f32x8::simd_from(simd, shear[a])),
            axes: axes_of,
            lanes: simd.from_bitmask_mask32x8(lanes),
        }
    }

    /// Entry distance of every lane into the box, and the mask of the `active` lanes that
    /// enter it before their `t_max`.
    #[inline(always)]
    pub(super) fn intersect_aabb(
        &self,
        node: &BvhNode,
        t_max: f32x8<S>,
        active: mask32x8<S>,
    ) -> (f32x8<S>, mask32x8<S>) {
        let splat = |v: [f32; 3]| axes(|a| self.simd.splat_f32x8(v[a]));
        let (t_near, entered) = slab_test(
            self.simd,
            (&self.origin, &self.inv_direction),
            splat(node.aabb_min),
            splat(node.aabb_max),
            t_max,
        );
        (t_near, entered & active)
    }

    /// Triangle `index` (`tri`) against the lanes of `lanes`: where it is nearer than a
    /// lane's `t`, the lane's hit becomes it and `t` takes its distance. Whether any lane
    /// hit it.
    #[inline(always)]
    pub(super) fn closest_triangle(
        &self,
        tri: &GpuTriangle,
        index: u32,
        lanes: mask32x8<S>,
        t: &mut f32x8<S>,
        hits: &mut [Hit; LANES],
    ) -> bool {
        let (tt, u, v, hit) = self.intersect_triangle(tri, *t);
        let hit = hit & lanes;
        if !hit.any_true() {
            return false;
        }
        *t = self.simd.select_f32x8(hit, tt, *t);
        record_hits(hits, hit, tt, (u, v), HitKind::Triangle, index);
        true
    }

    /// The watertight test on every lane, as [`traverse::intersect_triangle`] does it:
    /// `(t, u, v)` and the mask of the lanes that hit the triangle at `0 < t < t_max`.
    #[inline(always)]
    pub(super) fn intersect_triangle(
        &self,
        tri: &GpuTriangle,
        t_max: f32x8<S>,
    ) -> (f32x8<S>, f32x8<S>, f32x8<S>, mask32x8<S>) {
        let simd = self.simd;
        let triangle = match &self.axes {
            // The scalar vertices permuted, against the origins permuted once.
            PacketAxes::Shared(k, sheared_origin) => [tri.v0, tri.v1, tri.v2]
                .map(|v| axes(|a| simd.splat_f32x8(v[k[a]]) - sheared_origin[a])),
            PacketAxes::PerLane(is) => [tri.v0, tri.v1, tri.v2].map(|v| {
                let r = axes(|a| simd.splat_f32x8(v[a]) - self.origin[a]);
                axes(|a| {
                    let y_or_z = simd.select_f32x8(is[a][1], r[1], r[2]);
                    simd.select_f32x8(is[a][0], r[0], y_or_z)
                })
            }),
        };
        intersect_triangles(simd, &self.shear, triangle, t_max)
    }
}

/// The watertight test of `traverse::intersect_triangle` in eight lanes at once, with its
/// operations in the same order: eight rays against one triangle (the packets) or one ray
/// against eight (the eight-wide tree's leaves). `[a, b, c]` are the vertices less the
/// ray's origin, their axes permuted to the ray's `Shear::k`; `shear` is its `Shear::s`.
/// Returns each lane's `(t, u, v)` and the mask of the lanes that hit at `0 < t < t_max`.
#[inline(always)]
pub(super) fn intersect_triangles<S: Simd>(
    simd: S,
    shear: &[f32x8<S>; 3],
    [a, b, c]: [[f32x8<S>; 3]; 3],
    t_max: f32x8<S>,
) -> (f32x8<S>, f32x8<S>, f32x8<S>, mask32x8<S>) {
    let ax = a[0] - shear[0] * a[2];
    let ay = a[1] - shear[1] * a[2];
    let bx = b[0] - shear[0] * b[2];
    let by = b[1] - shear[1] * b[2];
    let cx = c[0] - shear[0] * c[2];
    let cy = c[1] - shear[1] * c[2];
    let u = cx * by - cy * bx;
    let v = ax * cy - ay * cx;
    let w = bx * ay - by * ax;
    let zero = simd.splat_f32x8(0.0);
    let negative =
        simd.simd_lt_f32x8(u, zero) | simd.simd_lt_f32x8(v, zero) | simd.simd_lt_f32x8(w, zero);
    let positive =
        simd.simd_gt_f32x8(u, zero) | simd.simd_gt_f32x8(v, zero) | simd.simd_gt_f32x8(w, zero);
    let det = u + v + w;
    let (az, bz, cz) = (shear[2] * a[2], shear[2] * b[2], shear[2] * c[2]);
    let inv_det = simd.splat_f32x8(1.0) / det;
    let t = (u * az + v * bz + w * cz) * inv_det;
    let hit = !(negative & positive)
        & simd.simd_ne_f32x8(det, zero)
        & simd.simd_gt_f32x8(t, zero)
        & simd.simd_lt_f32x8(t, t_max);
    (t, v * inv_det, w * inv_det, hit)
}

/// The slab test of `traverse::intersect_aabb` in eight lanes at once: eight rays against
/// one box (the packets) or one ray against eight boxes (the eight-wide tree). Returns each
/// lane's entry distance and the mask of the lanes that enter their box before `t_max`.
#[inline(always)]
pub(super) fn slab_test<S: Simd>(
    simd: S,
    (origin, inv_direction): (&[f32x8<S>; 3], &[f32x8<S>; 3]),
    lo: [f32x8<S>; 3],
    hi: [f32x8<S>; 3],
    t_max: f32x8<S>,
) -> (f32x8<S>, mask32x8<S>) {
    // Written out, not as a closure per axis: a closure that is not inlined runs
    // without the dispatched target features.
    let zero = simd.splat_f32x8(0.0);
    let (mut near, mut far) = ([zero; 3], [zero; 3]);
    for axis in 0..3 {
        let t0 = (lo[axis] - origin[axis]) * inv_direction[axis];
        let t1 = (hi[axis] - origin[axis]) * inv_direction[axis];
        near[axis] = simd.min_f32x8(t0, t1);
        far[axis] = simd.max_f32x8(t0, t1);
    }
    let t_near = simd.max_f32x8(
        simd.max_f32x8(simd.max_f32x8(near[0], near[1]), near[2]),
        zero,
    );
    let t_far = simd.min_f32x8(
        simd.min_f32x8(simd.min_f32x8(far[0], far[1]), far[2]),
        t_max,
    ) * simd.splat_f32x8(SLAB_FAR_SCALE);
    (t_near, simd.simd_le_f32x8(t_near, t_far))
}

/// The lanes of `mask`, one bit each.
#[inline(always)]
pub(super) fn bits<S: Simd>(mask: mask32x8<S>) -> u32 {
    mask.to_bitmask() as u32
}

/// Whether any lane of `mask` is set.
#[inline(always)]
pub(super) fn any<S: Simd>(simd: S, mask: mask32x8<S>) -> bool {
    simd.any_true_mask32x8(mask)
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
/// as a packet (the eight-wide tree when their origins are close, as camera rays' are,
/// else the binary one), others one by one.
#[inline]
pub fn closest_hit(scene: &PreparedScene, rays: &[Ray], t_max: &[f32]) -> [Hit; LANES] {
    closest_hit_at(simd::level(), scene, rays, t_max)
}

/// [`closest_hit`] on the SIMD `level`.
pub fn closest_hit_at(
    level: Level,
    scene: &PreparedScene,
    rays: &[Ray],
    t_max: &[f32],
) -> [Hit; LANES] {
    let mut hits = [Hit::none(f32::INFINITY); LANES];
    if rays.is_empty() {
        return hits;
    }
    if !coherent(rays) {
        let analytic = !scene.planes.is_empty() || !scene.spheres.is_empty();
        for (i, (ray, hit)) in rays.iter().zip(&mut hits).enumerate() {
            hit.t = t_max[i];
            if analytic {
                *hit = traverse::closest_analytic(scene, ray, t_max[i]);
            }
            if !scene.nodes.is_empty() {
                traverse::closest_triangle_at(level, scene, ray, hit);
            }
        }
        return hits;
    }
    for (hit, &t) in hits.iter_mut().zip(t_max) {
        hit.t = t;
    }
    let wide = scene
        .bvh8
        .as_ref()
        .filter(|wide| bvh8::packet_is_narrow(wide, rays));
    binary::STACK.with_borrow_mut(|stack| {
        simd::dispatch!(level, s => closest_packet_in(&RayPacket::new(s, rays), scene, wide, &mut hits, stack))
    });
    hits
}

/// [`closest_hit_at`] for a coherent packet: its planes and spheres, then its triangles
/// through the eight-wide tree where `wide` is given, else the binary one.
#[inline(always)]
fn closest_packet_in<S: Simd>(
    packet: &RayPacket<S>,
    scene: &PreparedScene,
    wide: Option<&crate::bvh::eight::Bvh8>,
    hits: &mut [Hit; LANES],
    stack: &mut binary::Stack,
) {
    if !scene.planes.is_empty() || !scene.spheres.is_empty() {
        closest_analytic_in(packet, scene, hits);
    }
    match wide {
        Some(wide) => bvh8::packet_closest_in(packet, wide, &scene.triangles, hits),
        None => binary::closest_in(packet, &scene.nodes, &scene.triangles, hits, stack),
    }
}

/// The lanes of `hit` take a hit of `kind` on primitive `index` at their `t` and `(u, v)`.
#[inline(always)]
fn record_hits<S: Simd>(
    hits: &mut [Hit; LANES],
    hit: mask32x8<S>,
    t: f32x8<S>,
    (u, v): (f32x8<S>, f32x8<S>),
    kind: HitKind,
    index: u32,
) {
    let (t, u, v) = (t.to_array(), u.to_array(), v.to_array());
    let mut lanes = bits(hit);
    while lanes != 0 {
        let lane = lanes.trailing_zeros() as usize;
        lanes &= lanes - 1;
        hits[lane] = Hit {
            t: t[lane],
            kind,
            index,
            u: u[lane],
            v: v[lane],
        };
    }
}

/// `traverse::closest_analytic` in every lane: each plane, then each sphere, replaces a
/// lane's hit where it is nearer, with the scalar test's operations in the same order.
#[inline(always)]
fn closest_analytic_in<S: Simd>(
    packet: &RayPacket<S>,
    scene: &PreparedScene,
    hits: &mut [Hit; LANES],
) {
    let simd = packet.simd;
    let [ox, oy, oz] = packet.origin;
    let [dx, dy, dz] = packet.direction;
    let mut t_lanes = [0.0; LANES];
    for (t, hit) in t_lanes.iter_mut().zip(hits.iter()) {
        *t = hit.t;
    }
    // Lanes without a ray take no hit.
    let t = f32x8::simd_from(simd, t_lanes);
    let mut t = simd.select_f32x8(packet.lanes, t, simd.splat_f32x8(f32::NEG_INFINITY));
    let zero = simd.splat_f32x8(0.0);
    for (i, plane) in scene.planes.iter().enumerate() {
        let [nx, ny, nz] = axes(|a| simd.splat_f32x8(plane.normal[a]));
        let denominator = nx * dx + ny * dy + nz * dz;
        let t_plane = -(nx * ox + ny * oy + nz * oz + simd.splat_f32x8(plane.d)) / denominator;
        let hit = simd.simd_ne_f32x8(denominator, zero)
            & simd.simd_gt_f32x8(t_plane, zero)
            & simd.simd_lt_f32x8(t_plane, t);
        if hit.any_true() {
            t = simd.select_f32x8(hit, t_plane, t);
            record_hits(hits, hit, t_plane, (zero, zero), HitKind::Plane, i as u32);
        }
    }
    for (i, sphere) in scene.spheres.iter().enumerate() {
        let [cx, cy, cz] = axes(|a| simd.splat_f32x8(sphere.center[a]));
        let (ocx, ocy, ocz) = (ox - cx, oy - cy, oz - cz);
        let b = ocx * dx + ocy * dy + ocz * dz;
        let c = ocx * ocx + ocy * ocy + ocz * ocz - simd.splat_f32x8(sphere.radius * sphere.radius);
        // A negative discriminant's root is NaN, and no comparison with NaN holds: the
        // scalar test's early return.
        let root = simd.sqrt_f32x8(b * b - c);
        let t_near = -b - root;
        let t_far = -b + root;
        let near = simd.simd_gt_f32x8(t_near, zero) & simd.simd_lt_f32x8(t_near, t);
        let far = simd.simd_gt_f32x8(t_far, zero) & simd.simd_lt_f32x8(t_far, t);
        let hit = near | far;
        if hit.any_true() {
            let t_sphere = simd.select_f32x8(near, t_near, t_far);
            t = simd.select_f32x8(hit, t_sphere, t);
            record_hits(hits, hit, t_sphere, (zero, zero), HitKind::Sphere, i as u32);
        }
    }
}

/// [`traverse::any_hit`] for up to [`LANES`] rays at once: bit
/// `i` is set when something blocks `rays[i]` before `t_max[i]`. Coherent rays walk the
/// BVH as a packet, others one by one.
#[inline]
pub fn any_hit(scene: &PreparedScene, rays: &[Ray], t_max: &[f32]) -> u32 {
    any_hit_at(simd::level(), scene, rays, t_max)
}

/// [`any_hit`] on the SIMD `level`.
pub fn any_hit_at(level: Level, scene: &PreparedScene, rays: &[Ray], t_max: &[f32]) -> u32 {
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
        blocked | binary::traverse_any(level, &scene.nodes, &scene.triangles, rays, limits)
    } else {
        for (i, ray) in rays.iter().enumerate() {
            if blocked >> i & 1 == 0 && traverse::any_triangle_at(level, scene, ray, limits[i]) {
                blocked |= 1 << i;
            }
        }
        blocked
    }
}
