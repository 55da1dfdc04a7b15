//! Ray queries over the prepared arrays: closest hit and any hit against planes, spheres
//! and the BVH's triangles, with the primitive tests of `shaders/traverse.glsl`.
//! `closest_hit` and `any_hit` take the triangles through the eight-wide tree (`bvh8`)
//! where the scene has one, else through the binary tree (`binary`, a packet of one).

use glam::Vec3;

use super::simd::{self, Level};
use super::{binary, bvh8, packet};
use crate::abi::{GpuPlane, GpuSphere, GpuTriangle, HitKind, SLAB_FAR_SCALE};
use crate::bvh::BvhNode;
use crate::prepare::PreparedScene;

/// A ray with a unit direction. Points at `t` in `(0, t_max)` are on it.
#[derive(Clone, Copy, Debug)]
pub struct Ray {
    pub origin: Vec3,
    pub direction: Vec3,
}

/// The closest intersection found so far.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub t: f32,
    pub kind: HitKind,
    /// A triangle's slot in BVH leaf order (`PreparedScene::triangles`), a sphere's or a
    /// plane's index.
    pub index: u32,
    /// Barycentric weights of `v1` and `v2` for triangles.
    pub u: f32,
    pub v: f32,
}

impl Hit {
    pub fn none(t_max: f32) -> Hit {
        Hit {
            t: t_max,
            kind: HitKind::None,
            index: 0,
            u: 0.0,
            v: 0.0,
        }
    }
}

/// Reciprocal direction for the slab test; a zero component becomes a huge finite value
/// of the same sign, so that `0 × ∞` never makes a NaN.
pub(crate) fn safe_inverse(d: Vec3) -> Vec3 {
    let fix = |c: f32| {
        if c.abs() < 1e-20 {
            if c.is_sign_negative() { -1e20 } else { 1e20 }
        } else {
            1.0 / c
        }
    };
    Vec3::new(fix(d.x), fix(d.y), fix(d.z))
}

/// Entry distance of the ray into the node's box, or `f32::INFINITY` on a miss or when the
/// box starts at or beyond `t_max`.
pub(crate) fn intersect_aabb(origin: Vec3, inv_dir: Vec3, node: &BvhNode, t_max: f32) -> f32 {
    let t0 = (Vec3::from(node.aabb_min) - origin) * inv_dir;
    let t1 = (Vec3::from(node.aabb_max) - origin) * inv_dir;
    let t_near = t0.min(t1).max_element().max(0.0);
    let t_far = t0.max(t1).min_element().min(t_max) * SLAB_FAR_SCALE;
    if t_near <= t_far {
        t_near
    } else {
        f32::INFINITY
    }
}

/// The shear of the watertight ray/triangle test (Woop, Benthin and Wald, "Watertight
/// Ray/Triangle Intersection", JCGT 2(1), 2013): `k[2]` is the axis of the direction's
/// largest magnitude, `k[0]` and `k[1]` the others in the order that keeps the winding,
/// and `s` shears the ray onto +z. Computed once a ray, as `shear_of` in
/// `shaders/traverse.glsl`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Shear {
    pub k: [usize; 3],
    pub s: [f32; 3],
}

impl Shear {
    #[inline(always)]
    pub(crate) fn of(d: Vec3) -> Shear {
        let a = d.abs();
        let kz = if a.x > a.y {
            if a.x > a.z { 0 } else { 2 }
        } else if a.y > a.z {
            1
        } else {
            2
        };
        let mut kx = if kz == 2 { 0 } else { kz + 1 };
        let mut ky = if kx == 2 { 0 } else { kx + 1 };
        if d[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        let inv = 1.0 / d[kz];
        Shear {
            k: [kx, ky, kz],
            s: [d[kx] * inv, d[ky] * inv, inv],
        }
    }
}

/// The watertight ray/triangle test of [`Shear`], both faces: a ray through an edge or a
/// vertex that triangles share hits at least one of them. Returns `(t, u, v)` (`u`
/// weighting `v1`, `v` weighting `v2`) when the ray hits the triangle at `0 < t < t_max`.
/// The reference of the SIMD test in `packet` and of `intersect_triangle` in
/// `shaders/traverse.glsl`, operation for operation (no fused multiply-add).
#[cfg(test)]
pub fn intersect_triangle(ray: &Ray, tri: &GpuTriangle, t_max: f32) -> Option<(f32, f32, f32)> {
    let Shear { k, s } = Shear::of(ray.direction);
    let rel = |v: [f32; 3]| Vec3::from(v) - ray.origin;
    let (a, b, c) = (rel(tri.v0), rel(tri.v1), rel(tri.v2));
    let ax = a[k[0]] - s[0] * a[k[2]];
    let ay = a[k[1]] - s[1] * a[k[2]];
    let bx = b[k[0]] - s[0] * b[k[2]];
    let by = b[k[1]] - s[1] * b[k[2]];
    let cx = c[k[0]] - s[0] * c[k[2]];
    let cy = c[k[1]] - s[1] * c[k[2]];
    let u = cx * by - cy * bx;
    let v = ax * cy - ay * cx;
    let w = bx * ay - by * ax;
    if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
        return None;
    }
    let det = u + v + w;
    if det == 0.0 {
        return None;
    }
    let (az, bz, cz) = (s[2] * a[k[2]], s[2] * b[k[2]], s[2] * c[k[2]]);
    let inv_det = 1.0 / det;
    let t = (u * az + v * bz + w * cz) * inv_det;
    (t > 0.0 && t < t_max).then_some((t, v * inv_det, w * inv_det))
}

/// The nearer root of `|o + t·d − c|² = r²` in `(0, t_max)`.
pub fn intersect_sphere(ray: &Ray, sphere: &GpuSphere, t_max: f32) -> Option<f32> {
    let oc = ray.origin - Vec3::from(sphere.center);
    let b = oc.dot(ray.direction);
    let c = oc.dot(oc) - sphere.radius * sphere.radius;
    let discriminant = b * b - c;
    if discriminant < 0.0 {
        return None;
    }
    let root = discriminant.sqrt();
    let t_near = -b - root;
    if t_near > 0.0 && t_near < t_max {
        return Some(t_near);
    }
    let t_far = -b + root;
    (t_far > 0.0 && t_far < t_max).then_some(t_far)
}

/// `t` where the ray crosses the plane, in `(0, t_max)`.
pub fn intersect_plane(ray: &Ray, plane: &GpuPlane, t_max: f32) -> Option<f32> {
    let normal = Vec3::from(plane.normal);
    let denominator = normal.dot(ray.direction);
    if denominator == 0.0 {
        return None;
    }
    let t = -(normal.dot(ray.origin) + plane.d) / denominator;
    (t > 0.0 && t < t_max).then_some(t)
}

/// The closest hit along `ray` before `t_max`: planes, then spheres, then the BVH.
#[inline]
pub fn closest_hit(scene: &PreparedScene, ray: &Ray, t_max: f32) -> Hit {
    let mut hit = closest_analytic(scene, ray, t_max);
    closest_triangle(scene, ray, &mut hit);
    hit
}

/// Replaces `hit` by the nearest triangle hit before `hit.t`, if any: through the wide
/// BVH where the scene has one.
#[inline]
pub fn closest_triangle(scene: &PreparedScene, ray: &Ray, hit: &mut Hit) {
    closest_triangle_at(simd::level(), scene, ray, hit);
}

/// [`closest_triangle`] with the wide BVH's lanes on the SIMD `level`.
#[inline]
pub fn closest_triangle_at(level: Level, scene: &PreparedScene, ray: &Ray, hit: &mut Hit) {
    match &scene.bvh8 {
        Some(wide) => bvh8::traverse_closest(level, wide, &scene.triangles, ray, hit),
        None => traverse_closest(&scene.nodes, &scene.triangles, ray, hit),
    }
}

/// The closest plane or sphere along `ray` before `t_max`.
pub fn closest_analytic(scene: &PreparedScene, ray: &Ray, t_max: f32) -> Hit {
    let mut hit = Hit::none(t_max);
    for (i, plane) in scene.planes.iter().enumerate() {
        if let Some(t) = intersect_plane(ray, plane, hit.t) {
            hit = Hit {
                t,
                kind: HitKind::Plane,
                index: i as u32,
                u: 0.0,
                v: 0.0,
            };
        }
    }
    for (i, sphere) in scene.spheres.iter().enumerate() {
        if let Some(t) = intersect_sphere(ray, sphere, hit.t) {
            hit = Hit {
                t,
                kind: HitKind::Sphere,
                index: i as u32,
                u: 0.0,
                v: 0.0,
            };
        }
    }
    hit
}

/// Whether anything blocks `ray` before `t_max`.
#[inline]
pub fn any_hit(scene: &PreparedScene, ray: &Ray, t_max: f32) -> bool {
    any_analytic(scene, ray, t_max) || any_triangle(scene, ray, t_max)
}

/// Whether a triangle blocks `ray` before `t_max`: through the wide BVH where the scene
/// has one.
#[inline]
pub fn any_triangle(scene: &PreparedScene, ray: &Ray, t_max: f32) -> bool {
    any_triangle_at(simd::level(), scene, ray, t_max)
}

/// [`any_triangle`] with the wide BVH's lanes on the SIMD `level`.
#[inline]
pub fn any_triangle_at(level: Level, scene: &PreparedScene, ray: &Ray, t_max: f32) -> bool {
    match &scene.bvh8 {
        Some(wide) => bvh8::traverse_any(level, wide, &scene.triangles, ray, t_max),
        None => traverse_any(&scene.nodes, &scene.triangles, ray, t_max),
    }
}

/// Whether a plane or a sphere blocks `ray` before `t_max`.
pub fn any_analytic(scene: &PreparedScene, ray: &Ray, t_max: f32) -> bool {
    scene
        .planes
        .iter()
        .any(|p| intersect_plane(ray, p, t_max).is_some())
        || scene
            .spheres
            .iter()
            .any(|s| intersect_sphere(ray, s, t_max).is_some())
}

/// Closest-hit traversal of the binary tree for one ray: the packets' walk
/// ([`binary::traverse_closest`]) with one lane, which visits the nearer child first.
pub fn traverse_closest(nodes: &[BvhNode], triangles: &[GpuTriangle], ray: &Ray, hit: &mut Hit) {
    let mut hits = [*hit; packet::LANES];
    binary::traverse_closest(
        simd::level(),
        nodes,
        triangles,
        std::slice::from_ref(ray),
        &mut hits,
    );
    *hit = hits[0];
}

/// Any-hit traversal of the binary tree for one ray: whether a triangle blocks it in
/// `(0, t_max)`, by the packets' walk with one lane.
pub fn traverse_any(nodes: &[BvhNode], triangles: &[GpuTriangle], ray: &Ray, t_max: f32) -> bool {
    let mut limits = [-1.0; packet::LANES];
    limits[0] = t_max;
    binary::traverse_any(
        simd::level(),
        nodes,
        triangles,
        std::slice::from_ref(ray),
        limits,
    ) != 0
}
