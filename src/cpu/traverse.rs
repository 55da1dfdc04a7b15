//! Ray queries over the prepared arrays: closest hit and any hit against planes, spheres
//! and the BVH's triangles. `traverse_closest` and `traverse_any` mirror
//! `shaders/traverse.glsl` function by function; `closest_hit` and `any_hit` take the
//! triangles through the eight-wide tree (`bvh8`) where the scene has one, which finds
//! the same hits faster.

use glam::Vec3;

use super::bvh8;
use super::simd::{self, Level};
use crate::layout::{GpuBvhNode, GpuPlane, GpuSphere, GpuTriangle, MAX_BVH_DEPTH};
use crate::prepared::PreparedScene;

/// `Hit::kind`: the ray hit nothing.
pub const HIT_NONE: u32 = 0;
/// `Hit::kind`: `index` is a triangle in BVH order.
pub const HIT_TRIANGLE: u32 = 1;
/// `Hit::kind`: `index` is a sphere.
pub const HIT_SPHERE: u32 = 2;
/// `Hit::kind`: `index` is a plane.
pub const HIT_PLANE: u32 = 3;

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
    pub kind: u32,
    pub index: u32,
    /// Barycentric weights of `v1` and `v2` for triangles.
    pub u: f32,
    pub v: f32,
}

impl Hit {
    pub fn none(t_max: f32) -> Hit {
        Hit {
            t: t_max,
            kind: HIT_NONE,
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
pub(crate) fn intersect_aabb(origin: Vec3, inv_dir: Vec3, node: &GpuBvhNode, t_max: f32) -> f32 {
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
pub fn closest_hit(scene: &PreparedScene, ray: &Ray, t_max: f32) -> Hit {
    let mut hit = closest_analytic(scene, ray, t_max);
    closest_triangle(scene, ray, &mut hit);
    hit
}

/// Replaces `hit` by the nearest triangle hit before `hit.t`, if any: through the wide
/// BVH where the scene has one.
pub fn closest_triangle(scene: &PreparedScene, ray: &Ray, hit: &mut Hit) {
    closest_triangle_at(simd::level(), scene, ray, hit);
}

/// [`closest_triangle`] with the wide BVH's lanes on the SIMD `level`.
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
                kind: HIT_PLANE,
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
                kind: HIT_SPHERE,
                index: i as u32,
                u: 0.0,
                v: 0.0,
            };
        }
    }
    hit
}

/// Whether anything blocks `ray` before `t_max`.
pub fn any_hit(scene: &PreparedScene, ray: &Ray, t_max: f32) -> bool {
    any_analytic(scene, ray, t_max) || any_triangle(scene, ray, t_max)
}

/// Whether a triangle blocks `ray` before `t_max`: through the wide BVH where the scene
/// has one.
pub fn any_triangle(scene: &PreparedScene, ray: &Ray, t_max: f32) -> bool {
    any_triangle_at(simd::level(), scene, ray, t_max)
}

/// [`any_triangle`] with the wide BVH's lanes on the SIMD `level`.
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

/// Closest-hit BVH traversal: visit the nearer child first, push the farther one.
pub fn traverse_closest(nodes: &[GpuBvhNode], triangles: &[GpuTriangle], ray: &Ray, hit: &mut Hit) {
    if nodes.is_empty() {
        return;
    }
    let inv_dir = safe_inverse(ray.direction);
    if intersect_aabb(ray.origin, inv_dir, &nodes[0], hit.t) == f32::INFINITY {
        return;
    }
    let mut stack = [0u32; MAX_BVH_DEPTH];
    let mut stack_size = 0;
    let mut current = 0u32;
    loop {
        let node = &nodes[current as usize];
        let mut descended = false;
        if node.count > 0 {
            for i in node.first..node.first + node.count {
                if let Some((t, u, v)) = intersect_triangle(ray, &triangles[i as usize], hit.t) {
                    *hit = Hit {
                        t,
                        kind: HIT_TRIANGLE,
                        index: i,
                        u,
                        v,
                    };
                }
            }
        } else {
            let left = node.first;
            let right = node.first + 1;
            let t_left = intersect_aabb(ray.origin, inv_dir, &nodes[left as usize], hit.t);
            let t_right = intersect_aabb(ray.origin, inv_dir, &nodes[right as usize], hit.t);
            if t_left != f32::INFINITY || t_right != f32::INFINITY {
                descended = true;
                if t_left == f32::INFINITY {
                    current = right;
                } else if t_right == f32::INFINITY {
                    current = left;
                } else if t_left <= t_right {
                    stack[stack_size] = right;
                    stack_size += 1;
                    current = left;
                } else {
                    stack[stack_size] = left;
                    stack_size += 1;
                    current = right;
                }
            }
        }
        if !descended {
            if stack_size == 0 {
                return;
            }
            stack_size -= 1;
            current = stack[stack_size];
        }
    }
}

/// Any-hit BVH traversal: stops at the first triangle in `(0, t_max)`.
pub fn traverse_any(
    nodes: &[GpuBvhNode],
    triangles: &[GpuTriangle],
    ray: &Ray,
    t_max: f32,
) -> bool {
    if nodes.is_empty() {
        return false;
    }
    let inv_dir = safe_inverse(ray.direction);
    if intersect_aabb(ray.origin, inv_dir, &nodes[0], t_max) == f32::INFINITY {
        return false;
    }
    let mut stack = [0u32; MAX_BVH_DEPTH];
    let mut stack_size = 0;
    let mut current = 0u32;
    loop {
        let node = &nodes[current as usize];
        let mut descended = false;
        if node.count > 0 {
            for i in node.first..node.first + node.count {
                if intersect_triangle(ray, &triangles[i as usize], t_max).is_some() {
                    return true;
                }
            }
        } else {
            let left = node.first;
            let right = node.first + 1;
            let hit_left =
                intersect_aabb(ray.origin, inv_dir, &nodes[left as usize], t_max) != f32::INFINITY;
            let hit_right =
                intersect_aabb(ray.origin, inv_dir, &nodes[right as usize], t_max) != f32::INFINITY;
            if hit_left || hit_right {
                descended = true;
                current = if hit_left { left } else { right };
                if hit_left && hit_right {
                    stack[stack_size] = right;
                    stack_size += 1;
                }
            }
        }
        if !descended {
            if stack_size == 0 {
                return false;
            }
            stack_size -= 1;
            current = stack[stack_size];
        }
    }
}
