//! Ray queries over the prepared arrays: closest hit and any hit against planes, spheres
//! and the BVH's triangles, with the primitive tests of `shaders/traverse.glsl`.
//! `closest_hit` and `any_hit` take the triangles through the eight-wide tree (`bvh8`)
//! where the scene has one, else through the binary tree (`binary`, a packet of one).

use glam::Vec3;

use super::simd::{self, Level};
use super::{binary, bvh8, packet};
use crate::abi::{GpuPlane, GpuSphere, GpuTriangle, HitKind};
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
    let t_far = t0.max(t1).min_element().min(t_max);
    if t_near <= t_far {
        t_near
    } else {
        f32::INFINITY
    }
}

/// Möller–Trumbore ("Fast, Minimum Storage Ray/Triangle Intersection", 1997), both faces.
/// Returns `(t, u, v)` when the ray hits the triangle at `0 < t < t_max`.
#[cfg(test)]
pub fn intersect_triangle(ray: &Ray, tri: &GpuTriangle, t_max: f32) -> Option<(f32, f32, f32)> {
    let v0 = Vec3::from(tri.v0);
    let e1 = Vec3::from(tri.v1) - v0;
    let e2 = Vec3::from(tri.v2) - v0;
    let p = ray.direction.cross(e2);
    let det = e1.dot(p);
    if det == 0.0 {
        return None;
    }
    let inv_det = 1.0 / det;
    let s = ray.origin - v0;
    let u = s.dot(p) * inv_det;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = ray.direction.dot(q) * inv_det;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = e2.dot(q) * inv_det;
    (t > 0.0 && t < t_max).then_some((t, u, v))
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
