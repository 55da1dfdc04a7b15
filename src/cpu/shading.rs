//! The illumination model and the three shading modes, as the CPU runs them. Mirrors
//! `shaders/shading.glsl` function by function, with the same names.
//!
//! With N the unit normal, L the unit vector to the light, V the unit vector to the eye,
//! R = 2(N·L)N − L and H = normalize(L + V), a point's colour is
//!
//! ```text
//! emission + ambient_m·global_ambient
//!   + Σ_i att_i·spot_i·(ambient_m·ambient_i
//!        + vis_i·[max(N·L, 0)·diffuse_m·diffuse_i + f_i·spec_i·specular_m·specular_i])
//! ```
//!
//! where `spec_i` is `max(R·V, 0)^n` or `max(N·H, 0)^n`, `f_i` is 0 when N·L ≤ 0, and
//! `vis_i` is 0 when a shadow ray finds anything before the light.
//!
//! Where the two sides may legitimately differ by an ulp: `pow` (GLSL's may be computed as
//! `exp2(n·log2(x))`), `normalize` (GLSL may use `inversesqrt`) and fused multiply-adds
//! the shader compiler may form.

use glam::{Vec2, Vec3};

use crate::abi::HitKind;
use crate::abi::*;
use crate::cpu::sampling::{ceil_sqrt, light_random, shading_seed, triangle_seed, vertex_seed};
use crate::cpu::traverse::{self, Hit, Ray};
use crate::prepare::PreparedScene;

/// Shadow rays start this far from the surface, relative to the point's magnitude
/// (`SHADOW_EPSILON · (1 + max |p_i|)`), along the geometric normal turned toward the side
/// the incoming ray came from.
pub const SHADOW_EPSILON: f32 = 1e-4;

/// `x^n` as OpenGL defines it: `x^0 = 1` for every `x`, 0 included.
pub fn pow_gl(x: f32, n: f32) -> f32 {
    if n == 0.0 {
        1.0
    } else if x <= 0.0 {
        0.0
    } else {
        x.powf(n)
    }
}

/// The offset that lifts a shadow ray's origin off the surface at `p`.
pub fn shadow_offset(p: Vec3) -> f32 {
    SHADOW_EPSILON * (1.0 + p.abs().max_element())
}

/// Direction to the light, distance to it (infinite for directional lights), and the
/// product of attenuation and spot factor at `p`.
pub fn light_geometry(light: &GpuLight, p: Vec3) -> (Vec3, f32, f32) {
    let position = Vec3::from(light.position);
    if light.kind == LIGHT_GL_DIRECTIONAL {
        return (position, f32::INFINITY, 1.0);
    }
    let to_light = position - p;
    let distance = to_light.length();
    let l = to_light / distance;
    let spot_direction = Vec3::from(light.spot_direction);
    let factor = if light.kind == LIGHT_GL_POSITIONAL {
        let attenuation = 1.0
            / (light.constant_attenuation
                + light.linear_attenuation * distance
                + light.quadratic_attenuation * distance * distance);
        let spot = if light.spot_cutoff_is_180 != 0 {
            1.0
        } else {
            let cos_angle = (-l).dot(spot_direction);
            if cos_angle < light.spot_cos_cutoff {
                0.0
            } else {
                pow_gl(cos_angle.max(0.0), light.spot_exponent)
            }
        };
        attenuation * spot
    } else {
        // KHR_lights_punctual: inverse square, windowed by the range when there is one.
        let mut attenuation = 1.0 / (distance * distance).max(1e-8);
        if light.range > 0.0 {
            let ratio = distance / light.range;
            let window = (1.0 - ratio * ratio * ratio * ratio).clamp(0.0, 1.0);
            attenuation *= window * window;
        }
        if light.kind == LIGHT_GLTF_SPOT {
            let cos_angle = spot_direction.dot(-l);
            let a = (cos_angle * light.cone_scale + light.cone_offset).clamp(0.0, 1.0);
            attenuation *= a * a;
        }
        attenuation
    };
    (l, distance, factor)
}

/// Two unit vectors completing the unit `n` to an orthonormal basis (Duff et al.,
/// "Building an Orthonormal Basis, Revisited", JCGT 2017).
pub fn orthonormal_basis(n: Vec3) -> (Vec3, Vec3) {
    let sign = if n.z >= 0.0 { 1.0 } else { -1.0 };
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    (
        Vec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x),
        Vec3::new(b, sign + n.y * n.y * a, -n.y),
    )
}

/// [`light_geometry`] for sample `sample` of a light: for area lights, a stratified random
/// point on the light (cell `sample` of a `ceil(√samples)`-column grid over the rectangle,
/// or over the disk of the sphere facing `p`, in radius² and angle), carrying `1/samples`
/// of the light with GL attenuation. Other lights have one sample, the light itself.
pub fn light_sample(
    light: &GpuLight,
    light_index: u32,
    p: Vec3,
    seed: u32,
    sample: u32,
) -> (Vec3, f32, f32) {
    if light.kind != LIGHT_AREA_RECT && light.kind != LIGHT_AREA_SPHERE {
        return light_geometry(light, p);
    }
    let columns = ceil_sqrt(light.samples);
    let rows = light.samples.div_ceil(columns);
    let a =
        ((sample % columns) as f32 + light_random(seed, light_index, sample, 0)) / columns as f32;
    let b = ((sample / columns) as f32 + light_random(seed, light_index, sample, 1)) / rows as f32;
    let position = Vec3::from(light.position);
    let q = if light.kind == LIGHT_AREA_RECT {
        position + a * Vec3::from(light.area_u) + b * Vec3::from(light.area_v)
    } else {
        let w = (p - position).normalize_or(Vec3::Z);
        let (u, v) = orthonormal_basis(w);
        let angle = std::f32::consts::TAU * a;
        position + light.radius * b.sqrt() * (angle.cos() * u + angle.sin() * v)
    };
    let to_light = q - p;
    let distance = to_light.length();
    let attenuation = 1.0
        / (light.constant_attenuation
            + light.linear_attenuation * distance
            + light.quadratic_attenuation * distance * distance);
    (
        to_light / distance,
        distance,
        attenuation / light.samples as f32,
    )
}

/// The specular base `max(R·V, 0)` or `max(N·H, 0)`.
pub fn specular_base(model: u32, n: Vec3, l: Vec3, v: Vec3) -> f32 {
    if model == SPECULAR_BLINN {
        let h = (l + v).normalize_or_zero();
        n.dot(h).max(0.0)
    } else {
        let r = 2.0 * n.dot(l) * n - l;
        r.dot(v).max(0.0)
    }
}

/// The illumination model at `p` with unit normal `n` (already facing the viewer), unit
/// direction to the viewer `v`, and `offset_normal`, the geometric normal on the viewer's
/// side, along which shadow rays leave the surface.
pub fn illuminate(
    scene: &PreparedScene,
    p: Vec3,
    n: Vec3,
    v: Vec3,
    offset_normal: Vec3,
    material: &GpuMaterial,
    seed: u32,
) -> Vec3 {
    let frame = &scene.frame;
    let ambient_m = Vec3::from(material.ambient);
    let diffuse_m = Vec3::from(material.diffuse);
    let specular_m = Vec3::from(material.specular);
    let mut color = Vec3::from(material.emission) + ambient_m * Vec3::from(frame.global_ambient);
    let shadow_origin = p + offset_normal * shadow_offset(p);
    for (light_index, light) in scene.lights.iter().enumerate() {
        for sample in 0..light.samples {
            let (l, distance, factor) = light_sample(light, light_index as u32, p, seed, sample);
            if factor <= 0.0 {
                continue;
            }
            let mut term = ambient_m * Vec3::from(light.ambient);
            let n_dot_l = n.dot(l);
            if n_dot_l > 0.0 {
                let visibility = if frame.shadows == 0 {
                    Vec3::ONE
                } else {
                    shadow_transmittance(
                        scene,
                        Ray {
                            origin: shadow_origin,
                            direction: l,
                        },
                        distance,
                    )
                };
                if visibility.max_element() > 0.0 {
                    let spec = pow_gl(
                        specular_base(frame.specular_model, n, l, v),
                        material.shininess,
                    );
                    term += visibility
                        * (n_dot_l * diffuse_m * Vec3::from(light.diffuse)
                            + spec * specular_m * Vec3::from(light.specular));
                }
            }
            color += factor * term;
        }
    }
    color
}

/// How much of a light reaches along a shadow ray: 1 when nothing is in the way, 0 when
/// an opaque surface is, and the product of the transparencies of the transparent
/// surfaces crossed otherwise (the shadow is tinted by them; refraction does not bend
/// shadow rays). Without transparent materials this is a plain any-hit query.
pub fn shadow_transmittance(scene: &PreparedScene, ray: Ray, t_max: f32) -> Vec3 {
    // Most shadow rays reach their light, which an any-hit query tells exactly (it tests
    // the same primitives over the same interval as the closest hits below) and sooner.
    if !traverse::any_hit(scene, &ray, t_max) {
        return Vec3::ONE;
    }
    if scene.frame.transparent_shadows == 0 {
        return Vec3::ZERO;
    }
    let mut transmittance = Vec3::ONE;
    let mut ray = ray;
    let mut remaining = t_max;
    for _ in 0..MAX_SHADOW_LAYERS {
        let hit = traverse::closest_hit(scene, &ray, remaining);
        if hit.kind == HitKind::None {
            return transmittance;
        }
        let material = &scene.materials[hit_material(scene, &hit) as usize];
        transmittance *= Vec3::from(material.transparency);
        if transmittance.max_element() <= 0.0 {
            return Vec3::ZERO;
        }
        let p = ray.origin + hit.t * ray.direction;
        let step = shadow_offset(p);
        ray.origin = p + step * ray.direction;
        remaining -= hit.t + step;
    }
    Vec3::ZERO
}

/// The material index of whatever `hit` hit.
pub fn hit_material(scene: &PreparedScene, hit: &Hit) -> u32 {
    match hit.kind {
        HitKind::Sphere => scene.spheres[hit.index as usize].material,
        HitKind::Plane => scene.planes[hit.index as usize].material,
        _ => scene.triangles[hit.index as usize].material,
    }
}

/// Unit direction from `p` to the viewer, for a point not on a primary ray: toward the
/// eye, or the camera's backward axis for an orthographic camera or a viewer at infinity
/// (GL_LIGHT_MODEL_LOCAL_VIEWER false).
pub fn view_direction(scene: &PreparedScene, p: Vec3) -> Vec3 {
    if scene.frame.projection == PROJECTION_ORTHOGRAPHIC || scene.frame.local_viewer == 0 {
        -Vec3::from(scene.frame.forward)
    } else {
        (Vec3::from(scene.frame.eye) - p).normalize()
    }
}

/// Unit direction to the viewer at a point `ray` hits: back along the ray, or the
/// camera's backward axis for a viewer at infinity.
pub fn ray_view(scene: &PreparedScene, ray: &Ray) -> Vec3 {
    if scene.frame.local_viewer == 0 {
        -Vec3::from(scene.frame.forward)
    } else {
        -ray.direction
    }
}

/// Front and back colours of vertex `index` for Gouraud shading: the model at the vertex
/// with its normal, and with its normal flipped (GL_LIGHT_MODEL_TWO_SIDE's back colour).
pub fn vertex_colors(scene: &PreparedScene, index: usize) -> [Vec3; 2] {
    let material_index = scene.vertex_materials[index];
    if material_index == NO_MATERIAL {
        return [Vec3::ZERO; 2];
    }
    let vertex = &scene.vertices[index];
    let material = &scene.materials[material_index as usize];
    let p = Vec3::from(vertex.position);
    let n = Vec3::from(vertex.normal);
    let v = view_direction(scene, p);
    let seed = vertex_seed(index as u32);
    [
        illuminate(scene, p, n, v, n, material, seed),
        illuminate(scene, p, -n, v, -n, material, seed),
    ]
}

/// What the model needs at a hit: the point, its normal facing the viewer, the direction
/// to the viewer, the normal shadow rays leave along, and the material; or, for Gouraud
/// shading, the colour already interpolated from the vertices. [`trace_from`] evaluates the
/// model at one place for every kind of hit, as the shader does (one inlined copy of
/// `illuminate` keeps the SIMD kernel small).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Surface {
    /// Where the ray hit the surface.
    pub hit_point: Vec3,
    /// Whether the ray arrives on the outside (the side the outward normal points to).
    pub entering: bool,
    /// Where the model is evaluated: the hit point, or a flat triangle's centroid.
    pub p: Vec3,
    pub n: Vec3,
    pub v: Vec3,
    pub offset_normal: Vec3,
    /// Whether `n` was turned around to face the viewer: the surface's front normal is
    /// `-n`, which lights it without GL_LIGHT_MODEL_TWO_SIDE.
    pub back_face: bool,
    pub material: u32,
    /// `Some` when the colour is already known (Gouraud).
    pub color: Option<Vec3>,
    /// The material's texture at the hit's UV (white without one): it multiplies the
    /// ambient and diffuse colours, and a Gouraud colour as GL_MODULATE does.
    pub tint: Vec3,
    /// The seed of the shading point's random numbers, or `SEED_FROM_PIXEL` to take the
    /// ray's (flat triangles keep one seed for all their pixels).
    pub seed_key: u32,
}

/// The shading inputs at `hit`: exact normals for spheres and planes, the triangle's
/// shading mode for meshes.
pub fn surface_at(
    scene: &PreparedScene,
    ray: &Ray,
    hit: &Hit,
    vertex_colors: &[[Vec3; 2]],
) -> Surface {
    let p = ray.origin + hit.t * ray.direction;
    let v = ray_view(scene, ray);
    let (n, material) = match hit.kind {
        HitKind::Sphere => {
            let sphere = &scene.spheres[hit.index as usize];
            (
                (p - Vec3::from(sphere.center)) / sphere.radius,
                sphere.material,
            )
        }
        HitKind::Plane => {
            let plane = &scene.planes[hit.index as usize];
            (Vec3::from(plane.normal), plane.material)
        }
        _ => return triangle_surface(scene, ray, hit, p, vertex_colors),
    };
    let entering = n.dot(ray.direction) <= 0.0;
    let n = if entering { n } else { -n };
    Surface {
        hit_point: p,
        entering,
        p,
        n,
        v,
        offset_normal: n,
        back_face: !entering,
        material,
        color: None,
        tint: Vec3::ONE,
        seed_key: SEED_FROM_PIXEL,
    }
}

fn triangle_surface(
    scene: &PreparedScene,
    ray: &Ray,
    hit: &Hit,
    p: Vec3,
    vertex_colors: &[[Vec3; 2]],
) -> Surface {
    let tri = &scene.triangles[hit.index as usize];
    let [i0, i1, i2] = scene.triangle_indices[tri.scene_index as usize].vertices;
    let [a, b, c] = [i0, i1, i2].map(|i| &scene.vertices[i as usize]);
    let v0 = Vec3::from(tri.v0);
    let v1 = Vec3::from(tri.v1);
    let v2 = Vec3::from(tri.v2);
    // The face normal, turned to agree with the vertex normals, so that "front" means the
    // side the mesh's normals point to whatever the winding.
    let mut face_normal = (v1 - v0).cross(v2 - v0).normalize();
    let normal_sum = Vec3::from(a.normal) + Vec3::from(b.normal) + Vec3::from(c.normal);
    if face_normal.dot(normal_sum) < 0.0 {
        face_normal = -face_normal;
    }
    let front = face_normal.dot(ray.direction) <= 0.0;
    let toward_viewer = if front { face_normal } else { -face_normal };
    let w = 1.0 - hit.u - hit.v;
    let mut surface = Surface {
        hit_point: p,
        entering: front,
        p,
        n: toward_viewer,
        v: ray_view(scene, ray),
        offset_normal: toward_viewer,
        back_face: !front,
        material: tri.material,
        color: None,
        tint: Vec3::ONE,
        seed_key: SEED_FROM_PIXEL,
    };
    let texture = scene.materials[tri.material as usize].texture;
    if texture != NO_TEXTURE {
        let uv =
            w * Vec2::new(a.u, a.v) + hit.u * Vec2::new(b.u, b.v) + hit.v * Vec2::new(c.u, c.v);
        surface.tint =
            crate::cpu::texture::sample(&scene.textures[texture as usize], &scene.texels, uv);
    }
    if tri.shading == SHADING_FLAT {
        let centroid = (v0 + v1 + v2) / 3.0;
        let v = view_direction(scene, centroid);
        let facing = face_normal.dot(v) >= 0.0;
        let n = if facing { face_normal } else { -face_normal };
        surface.p = centroid;
        surface.n = n;
        surface.v = v;
        surface.offset_normal = n;
        surface.back_face = !facing;
        surface.seed_key = triangle_seed(tri.scene_index);
    } else if tri.shading == SHADING_GOURAUD && !vertex_colors.is_empty() {
        // Without two-sided lighting both sides take the front colour, as in OpenGL.
        let side = if front || scene.frame.two_side == 0 {
            0
        } else {
            1
        };
        surface.color = Some(
            w * vertex_colors[i0 as usize][side]
                + hit.u * vertex_colors[i1 as usize][side]
                + hit.v * vertex_colors[i2 as usize][side],
        );
    } else {
        let interpolated =
            w * Vec3::from(a.normal) + hit.u * Vec3::from(b.normal) + hit.v * Vec3::from(c.normal);
        let n = interpolated.normalize_or_zero();
        surface.n = if front { n } else { -n };
    }
    surface
}

/// Below this weight (the largest channel of the product of weights along the path) a
/// reflected or refracted ray is not traced: it could not change an 8-bit level by more
/// than half.
pub const MIN_RAY_WEIGHT: f32 = 0.5 / 255.0;

/// A ray of the Whitted ray tree waiting to be traced, with the weight its colour
/// carries into the pixel.
#[derive(Clone, Copy, Debug)]
struct PendingRay {
    ray: Ray,
    weight: Vec3,
    depth: u32,
}

/// Weights of the reflected and refracted rays at a surface, and the refracted direction
/// (none on total internal reflection). `n` faces the incoming ray `d`; `entering` says
/// whether `d` arrives from outside the material (ratio 1/ior) or from inside (ior).
/// Without Fresnel the weights are the material's reflectivity and transparency; with it,
/// Schlick's `F` splits the transparent share: reflected `reflectivity + transparency·F`,
/// refracted `transparency·(1 − F)`. On total internal reflection the refracted weight
/// goes to the reflected ray.
pub fn split_weights(
    material: &GpuMaterial,
    n: Vec3,
    d: Vec3,
    entering: bool,
) -> (Vec3, Vec3, Option<Vec3>) {
    let reflectivity = Vec3::from(material.reflectivity);
    let transparency = Vec3::from(material.transparency);
    let cos_i = (-n.dot(d)).max(0.0);
    let eta = if entering {
        1.0 / material.ior
    } else {
        material.ior
    };
    let k = 1.0 - eta * eta * (1.0 - cos_i * cos_i);
    if k < 0.0 {
        return (reflectivity + transparency, Vec3::ZERO, None);
    }
    let cos_t = k.sqrt();
    let refracted = eta * d + (eta * cos_i - cos_t) * n;
    if material.fresnel == 0 {
        return (reflectivity, transparency, Some(refracted));
    }
    let r0 = (1.0 - material.ior) / (1.0 + material.ior);
    let r0 = r0 * r0;
    // Schlick uses the angle on the optically thinner side.
    let cos = if entering { cos_i } else { cos_t };
    let m = 1.0 - cos;
    let fresnel = r0 + (1.0 - r0) * (m * m * m * m * m);
    (
        reflectivity + transparency * fresnel,
        transparency * (1.0 - fresnel),
        Some(refracted),
    )
}

/// The local model where `ray` hits `hit`, and the surface for the rays that follow.
pub fn local_color(
    scene: &PreparedScene,
    ray: &Ray,
    hit: &Hit,
    vertex_colors: &[[Vec3; 2]],
    node_seed: u32,
) -> (Vec3, Surface) {
    let s = surface_at(scene, ray, hit, vertex_colors);
    if let Some(c) = s.color {
        return (c * s.tint, s);
    }
    let material = &scene.materials[s.material as usize];
    let mut textured = *material;
    textured.ambient = (Vec3::from(material.ambient) * s.tint).into();
    textured.diffuse = (Vec3::from(material.diffuse) * s.tint).into();
    let seed = if s.seed_key == SEED_FROM_PIXEL {
        node_seed
    } else {
        s.seed_key
    };
    // A back face is lit with its normal facing the viewer under two-sided lighting, and
    // with its front normal otherwise; shadow rays leave on the viewer's side either way.
    let n = if s.back_face && scene.frame.two_side == 0 {
        -s.n
    } else {
        s.n
    };
    (
        illuminate(scene, s.p, n, s.v, s.offset_normal, &textured, seed),
        s,
    )
}

/// The colour seen along a camera ray whose closest hit is `first_hit` (the renderer
/// finds it for a packet of camera rays at once): the local model at every hit, plus the
/// reflected and refracted rays' colours with their weights, to `max_depth` bounces.
/// Mirrors `trace` in `shaders/shading.glsl`: the tree is walked with an explicit stack
/// in the order the shader walks it (reflected ray first), so both backends add the same
/// terms in the same order.
///
/// `pixel` and `sample` seed the area lights' random numbers, with the ray's place in the
/// walk.
pub fn trace_from(
    scene: &PreparedScene,
    camera_ray: Ray,
    first_hit: Hit,
    vertex_colors: &[[Vec3; 2]],
    pixel: u32,
    sample: u32,
) -> Vec3 {
    if first_hit.kind == HitKind::None {
        // What the walk below adds for a camera ray that hits nothing (its weight is
        // one), without setting up its stack.
        return Vec3::ZERO + Vec3::ONE * Vec3::from(scene.frame.background);
    }
    let mut stack = [PendingRay {
        ray: camera_ray,
        weight: Vec3::ONE,
        depth: 0,
    }; MAX_RAY_DEPTH as usize + 1];
    let mut stack_size = 1;
    let mut color = Vec3::ZERO;
    let mut node = 0u32;
    while stack_size > 0 {
        stack_size -= 1;
        let pending = stack[stack_size];
        let node_seed = shading_seed(pixel, sample, node);
        node += 1;
        let ray = pending.ray;
        let hit = if node == 1 {
            first_hit
        } else {
            traverse::closest_hit(scene, &ray, f32::INFINITY)
        };
        if hit.kind == HitKind::None {
            color += pending.weight * Vec3::from(scene.frame.background);
            continue;
        }
        let (local, s) = local_color(scene, &ray, &hit, vertex_colors, node_seed);
        let material = &scene.materials[s.material as usize];
        color += pending.weight * local;
        if pending.depth >= scene.frame.max_depth {
            continue;
        }
        let (reflected_weight, refracted_weight, refracted) =
            split_weights(material, s.n, ray.direction, s.entering);
        let offset = s.offset_normal * shadow_offset(s.hit_point);
        let refracted_weight = pending.weight * refracted_weight;
        if let Some(direction) =
            refracted.filter(|_| refracted_weight.max_element() >= MIN_RAY_WEIGHT)
        {
            stack[stack_size] = PendingRay {
                ray: Ray {
                    origin: s.hit_point - offset,
                    direction: direction.normalize(),
                },
                weight: refracted_weight,
                depth: pending.depth + 1,
            };
            stack_size += 1;
        }
        let reflected_weight = pending.weight * reflected_weight;
        if reflected_weight.max_element() >= MIN_RAY_WEIGHT {
            let d = ray.direction;
            stack[stack_size] = PendingRay {
                ray: Ray {
                    origin: s.hit_point + offset,
                    direction: (d - 2.0 * d.dot(s.n) * s.n).normalize(),
                },
                weight: reflected_weight,
                depth: pending.depth + 1,
            };
            stack_size += 1;
        }
    }
    color
}

/// An output beside the image for the pixel-centre camera `ray` of pixel `pixel`: depth,
/// normal, albedo, primitive or shadow at the first hit ([`Aov::Color`] is not one).
pub fn aov_value(scene: &PreparedScene, ray: &Ray, aov: Aov, pixel: u32) -> Vec3 {
    let hit = traverse::closest_hit(scene, ray, f32::INFINITY);
    if hit.kind == HitKind::None {
        return Vec3::ZERO;
    }
    if aov == Aov::Depth {
        return Vec3::splat(hit.t);
    }
    if aov == Aov::Primitive {
        let index = if hit.kind == HitKind::Triangle {
            scene.triangles[hit.index as usize].scene_index
        } else {
            hit.index
        };
        return Vec3::new(hit.kind.code() as f32, index as f32, 0.0);
    }
    // Gouraud colours are not needed for any of the others.
    let s = surface_at(scene, ray, &hit, &[]);
    if aov == Aov::Normal {
        return s.n;
    }
    if aov == Aov::Albedo {
        return Vec3::from(scene.materials[s.material as usize].diffuse) * s.tint;
    }
    let seed = if s.seed_key == SEED_FROM_PIXEL {
        shading_seed(pixel, 0, 0)
    } else {
        s.seed_key
    };
    let origin = s.p + s.offset_normal * shadow_offset(s.p);
    let mut visible = Vec3::ZERO;
    let mut count = 0u32;
    for (light_index, light) in scene.lights.iter().enumerate() {
        for sample in 0..light.samples {
            let (l, distance, _) = light_sample(light, light_index as u32, s.p, seed, sample);
            visible += shadow_transmittance(
                scene,
                Ray {
                    origin,
                    direction: l,
                },
                distance,
            );
            count += 1;
        }
    }
    if count == 0 {
        Vec3::ONE
    } else {
        visible / count as f32
    }
}
