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

use glam::{Vec2, Vec3, Vec4};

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
/// an opaque surface is, and the product of what the see-through surfaces crossed let
/// pass otherwise ([`hit_transmittance`]; refraction does not bend shadow rays). Without
/// see-through materials this is a plain any-hit query.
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
        transmittance *= hit_transmittance(scene, &hit);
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

/// What a surface lets through to a shadow ray at `hit`: all of it at a cut-out, `1 − α`
/// plus `α` of its transparency where it is blended, its transparency elsewhere.
pub fn hit_transmittance(scene: &PreparedScene, hit: &Hit) -> Vec3 {
    let material = &scene.materials[hit_material(scene, hit) as usize];
    let transparency = Vec3::from(material.transparency);
    if material.alpha_mode == ALPHA_OPAQUE {
        return transparency;
    }
    let coverage = hit_coverage(scene, hit, material);
    if material.alpha_mode == ALPHA_MASK {
        let maps = &scene.material_maps[material.maps as usize];
        return if coverage < maps.alpha_cutoff {
            Vec3::ONE
        } else {
            transparency
        };
    }
    Vec3::splat(1.0 - coverage) + coverage * transparency
}

/// The material index of whatever `hit` hit.
pub fn hit_material(scene: &PreparedScene, hit: &Hit) -> u32 {
    match hit.kind {
        HitKind::Sphere => scene.spheres[hit.index as usize].material,
        HitKind::Plane => scene.planes[hit.index as usize].material,
        _ => scene.triangles[hit.index as usize].material,
    }
}

/// A triangle hit's vertex attributes, interpolated with its barycentric weights.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Attributes {
    pub uv0: Vec2,
    pub uv1: Vec2,
    /// Linear RGBA, white without vertex colours.
    pub color: Vec4,
    /// Interpolated tangent (not normalised) and handedness; zero without tangents.
    pub tangent: Vec4,
}

/// The attributes at barycentric weights `(w, u, v)` of the vertices `[i0, i1, i2]`.
pub fn attributes_at(scene: &PreparedScene, vertices: [u32; 3], u: f32, v: f32) -> Attributes {
    let w = 1.0 - u - v;
    let [a, b, c] = vertices.map(|i| &scene.vertices[i as usize]);
    let uv0 = w * Vec2::new(a.u, a.v) + u * Vec2::new(b.u, b.v) + v * Vec2::new(c.u, c.v);
    if scene.frame.vertex_attributes == 0 {
        return Attributes {
            uv0,
            uv1: Vec2::ZERO,
            color: Vec4::ONE,
            tangent: Vec4::ZERO,
        };
    }
    let [a, b, c] = vertices.map(|i| &scene.vertex_attributes[i as usize]);
    Attributes {
        uv0,
        uv1: w * Vec2::new(a.u1, a.v1) + u * Vec2::new(b.u1, b.v1) + v * Vec2::new(c.u1, c.v1),
        color: w * Vec4::from(a.color) + u * Vec4::from(b.color) + v * Vec4::from(c.color),
        tangent: w * Vec4::from(a.tangent) + u * Vec4::from(b.tangent) + v * Vec4::from(c.tangent),
    }
}

/// The texture in slot `slot` of `maps` at the attributes' coordinates, or `None` for an
/// empty slot.
pub fn sample_slot(
    scene: &PreparedScene,
    maps: &GpuMaterialMaps,
    slot: u32,
    attributes: &Attributes,
) -> Option<Vec4> {
    let slot = &scene.texture_slots[(maps.first_slot + slot) as usize];
    if slot.texture == NO_TEXTURE {
        return None;
    }
    let uv = crate::cpu::texture::slot_uv(slot, attributes.uv0, attributes.uv1);
    let texture = slot.texture as usize;
    Some(crate::cpu::texture::sample(
        &scene.textures[texture],
        &scene.texels[texture],
        uv,
    ))
}

/// The coverage (alpha) of `material` at `hit`: its factor times the base-colour texture's
/// and the vertex colour's alpha on triangles, its factor on spheres and planes.
pub fn hit_coverage(scene: &PreparedScene, hit: &Hit, material: &GpuMaterial) -> f32 {
    if material.maps == NO_MAPS {
        return 1.0;
    }
    let maps = &scene.material_maps[material.maps as usize];
    if hit.kind != HitKind::Triangle {
        return maps.alpha;
    }
    let tri = &scene.triangles[hit.index as usize];
    let vertices = scene.triangle_indices[tri.scene_index as usize].vertices;
    let attributes = attributes_at(scene, vertices, hit.u, hit.v);
    let base = sample_slot(scene, maps, SLOT_BASE_COLOR, &attributes).unwrap_or(Vec4::ONE);
    maps.alpha * base.w * attributes.color.w
}

/// The triangle's face normal, turned to agree with its vertex normals, so that "front"
/// means the side the mesh's normals point to whatever the winding.
pub fn oriented_face_normal(scene: &PreparedScene, tri: &GpuTriangle) -> Vec3 {
    let [i0, i1, i2] = scene.triangle_indices[tri.scene_index as usize].vertices;
    let [a, b, c] = [i0, i1, i2].map(|i| &scene.vertices[i as usize]);
    let v0 = Vec3::from(tri.v0);
    let face_normal = (Vec3::from(tri.v1) - v0)
        .cross(Vec3::from(tri.v2) - v0)
        .normalize();
    let normal_sum = Vec3::from(a.normal) + Vec3::from(b.normal) + Vec3::from(c.normal);
    if face_normal.dot(normal_sum) < 0.0 {
        -face_normal
    } else {
        face_normal
    }
}

/// Whether a ray along `direction` passes through `hit` as if nothing were there: a
/// cut-out (alpha below the cutoff), or with `cull_back_faces`, the back face of a
/// single-sided material.
pub fn is_see_through(
    scene: &PreparedScene,
    direction: Vec3,
    hit: &Hit,
    cull_back_faces: bool,
) -> bool {
    if hit.kind != HitKind::Triangle {
        return false;
    }
    let tri = &scene.triangles[hit.index as usize];
    let material = &scene.materials[tri.material as usize];
    if cull_back_faces
        && material.double_sided == 0
        && oriented_face_normal(scene, tri).dot(direction) > 0.0
    {
        return true;
    }
    material.alpha_mode == ALPHA_MASK
        && hit_coverage(scene, hit, material)
            < scene.material_maps[material.maps as usize].alpha_cutoff
}

/// The first surface `ray` sees, from `hit`, the closest one it hits before `t_max`:
/// see-through surfaces ([`is_see_through`]) are stepped over, up to
/// `MAX_SKIPPED_SURFACES` of them.
pub fn first_seen(
    scene: &PreparedScene,
    ray: &Ray,
    hit: Hit,
    t_max: f32,
    cull_back_faces: bool,
) -> Hit {
    if scene.frame.see_through == 0 {
        return hit;
    }
    let d = ray.direction;
    let mut current = hit;
    let mut origin = ray.origin;
    let mut travelled = 0.0;
    for _ in 0..MAX_SKIPPED_SURFACES {
        if current.kind == HitKind::None || !is_see_through(scene, d, &current, cull_back_faces) {
            break;
        }
        let p = origin + current.t * d;
        let step = shadow_offset(p);
        origin = p + step * d;
        travelled += current.t + step;
        current = traverse::closest_hit(
            scene,
            &Ray {
                origin,
                direction: d,
            },
            t_max - travelled,
        );
    }
    if current.kind != HitKind::None {
        current.t += travelled;
    }
    current
}

/// What a ray that hits nothing sees along the unit direction `d`: the environment, or
/// the background colour.
pub fn background(scene: &PreparedScene, d: Vec3) -> Vec3 {
    let frame = &scene.frame;
    if frame.environment == NO_TEXTURE {
        return Vec3::from(frame.background);
    }
    let uv = crate::cpu::texture::environment_uv(d, frame.environment_sin, frame.environment_cos);
    let texture = frame.environment as usize;
    crate::cpu::texture::sample(&scene.textures[texture], &scene.texels[texture], uv).truncate()
        * frame.environment_intensity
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
/// to the viewer, the normal shadow rays leave along, and the material's terms there; or,
/// for Gouraud shading, the colour already interpolated from the vertices. [`trace_from`]
/// evaluates the model at one place for every kind of hit, as the shader does (one inlined
/// copy of `illuminate` keeps the SIMD kernel small).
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
    /// The material's terms here, its textures and vertex colours applied
    /// ([`textured_terms`]).
    pub terms: GpuMaterial,
    /// `Some` when the colour is already known (Gouraud).
    pub color: Option<Vec3>,
    /// What multiplies a Gouraud colour, as GL_MODULATE does: the base-colour texture
    /// times the vertex colour (white without them).
    pub tint: Vec3,
    /// The share of the surface the ray sees: its alpha where it is blended, else 1.
    pub coverage: f32,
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
    let mut terms = scene.materials[material as usize];
    let coverage = if terms.alpha_mode == ALPHA_BLEND {
        scene.material_maps[terms.maps as usize].alpha
    } else {
        1.0
    };
    blend_terms(&mut terms, coverage);
    Surface {
        hit_point: p,
        entering,
        p,
        n,
        v,
        offset_normal: n,
        back_face: !entering,
        material,
        terms,
        color: None,
        tint: Vec3::ONE,
        coverage,
        seed_key: SEED_FROM_PIXEL,
    }
}

/// The OpenGL terms of glTF's metallic-roughness model at a textured point
/// ([`crate::scene::Pbr::terms`], the mapping the glTF loader applies to the factors).
pub fn pbr_terms(
    terms: &mut GpuMaterial,
    base: Vec3,
    metallic: f32,
    roughness: f32,
    transmission: f32,
) {
    let pbr = crate::scene::Pbr {
        base_color: base,
        metallic,
        roughness,
        transmission,
    }
    .terms();
    terms.ambient = pbr.ambient.into();
    terms.diffuse = pbr.diffuse.into();
    terms.specular = pbr.specular.into();
    terms.shininess = pbr.shininess;
    terms.reflectivity = pbr.reflectivity.into();
    terms.transparency = pbr.transparency.into();
}

/// A blended surface's terms for the share `coverage` of it a ray sees: the rest is seen
/// through, straight on (index of refraction 1), and its reflections are that much weaker.
pub fn blend_terms(terms: &mut GpuMaterial, coverage: f32) {
    if terms.alpha_mode != ALPHA_BLEND {
        return;
    }
    let transparency = Vec3::from(terms.transparency);
    terms.transparency = (Vec3::splat(1.0 - coverage) + coverage * transparency).into();
    terms.reflectivity = (coverage * Vec3::from(terms.reflectivity)).into();
    terms.ior = 1.0;
    terms.fresnel = 0;
}

/// The material's terms at a triangle point with `attributes`: the base-colour texture and
/// vertex colour multiply the ambient and diffuse colours (or, for a glTF material, the
/// base colour the terms derive from, with the metallic-roughness texture's metalness in B
/// and roughness in G), the emissive texture the emission, and occlusion (R) the ambient.
/// Returns the terms, the tint (base colour texture times vertex colour) and the coverage.
pub fn textured_terms(
    scene: &PreparedScene,
    material: &GpuMaterial,
    attributes: &Attributes,
) -> (GpuMaterial, Vec3, f32) {
    let mut terms = *material;
    let mut tint = attributes.color.truncate();
    let mut coverage = attributes.color.w;
    if material.maps == NO_MAPS {
        terms.ambient = (Vec3::from(terms.ambient) * tint).into();
        terms.diffuse = (Vec3::from(terms.diffuse) * tint).into();
        return (terms, tint, 1.0);
    }
    let maps = &scene.material_maps[material.maps as usize];
    let base = sample_slot(scene, maps, SLOT_BASE_COLOR, attributes).unwrap_or(Vec4::ONE);
    tint *= base.truncate();
    coverage *= maps.alpha * base.w;
    let mut metallic_roughness = None;
    if maps.pbr != 0 {
        metallic_roughness = sample_slot(scene, maps, SLOT_METALLIC_ROUGHNESS, attributes);
        let mr = metallic_roughness.unwrap_or(Vec4::ONE);
        pbr_terms(
            &mut terms,
            Vec3::from(maps.base_color) * tint,
            maps.metallic * mr.z,
            maps.roughness * mr.y,
            maps.transmission,
        );
    } else {
        terms.ambient = (Vec3::from(terms.ambient) * tint).into();
        terms.diffuse = (Vec3::from(terms.diffuse) * tint).into();
    }
    if let Some(emission) = sample_slot(scene, maps, SLOT_EMISSION, attributes) {
        terms.emission = (Vec3::from(terms.emission) * emission.truncate()).into();
    }
    // Occlusion is often packed into the metallic-roughness texture's R (an "ORM"
    // texture): one sample serves both.
    let slot = |k: u32| &scene.texture_slots[(maps.first_slot + k) as usize];
    let occlusion = match metallic_roughness {
        Some(mr) if slot(SLOT_OCCLUSION) == slot(SLOT_METALLIC_ROUGHNESS) => Some(mr),
        _ => sample_slot(scene, maps, SLOT_OCCLUSION, attributes),
    };
    if let Some(occlusion) = occlusion {
        let scale = 1.0 + maps.occlusion_strength * (occlusion.x - 1.0);
        terms.ambient = (Vec3::from(terms.ambient) * scale).into();
    }
    let coverage = if material.alpha_mode == ALPHA_BLEND {
        coverage
    } else {
        1.0
    };
    blend_terms(&mut terms, coverage);
    (terms, tint, coverage)
}

/// The shading normal with the material's normal map applied: the map's tangent-space
/// normal (`2·texel − 1`, X and Y scaled by `normal_scale`) carried into the frame of the
/// interpolated normal `n` (unit), the tangent (made orthogonal to `n`) and the bitangent
/// `cross(n, t) · w`. `n` as it is without a map or a tangent.
pub fn normal_mapped(
    scene: &PreparedScene,
    material: &GpuMaterial,
    attributes: &Attributes,
    n: Vec3,
) -> Vec3 {
    if material.maps == NO_MAPS || attributes.tangent.w == 0.0 {
        return n;
    }
    let maps = &scene.material_maps[material.maps as usize];
    let Some(texel) = sample_slot(scene, maps, SLOT_NORMAL, attributes) else {
        return n;
    };
    let t = attributes.tangent.truncate();
    let t = (t - n * n.dot(t)).normalize_or_zero();
    if t == Vec3::ZERO {
        return n;
    }
    let handedness = if attributes.tangent.w < 0.0 {
        -1.0
    } else {
        1.0
    };
    let b = n.cross(t) * handedness;
    let m = texel.truncate() * 2.0 - Vec3::ONE;
    let m = Vec3::new(m.x * maps.normal_scale, m.y * maps.normal_scale, m.z);
    (t * m.x + b * m.y + n * m.z).normalize_or(n)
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
    let face_normal = oriented_face_normal(scene, tri);
    let front = face_normal.dot(ray.direction) <= 0.0;
    let toward_viewer = if front { face_normal } else { -face_normal };
    let w = 1.0 - hit.u - hit.v;
    let material = &scene.materials[tri.material as usize];
    let attributes = attributes_at(scene, [i0, i1, i2], hit.u, hit.v);
    let (terms, tint, coverage) = textured_terms(scene, material, &attributes);
    let mut surface = Surface {
        hit_point: p,
        entering: front,
        p,
        n: toward_viewer,
        v: ray_view(scene, ray),
        offset_normal: toward_viewer,
        back_face: !front,
        material: tri.material,
        terms,
        color: None,
        tint,
        coverage,
        seed_key: SEED_FROM_PIXEL,
    };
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
        let n = normal_mapped(
            scene,
            material,
            &attributes,
            interpolated.normalize_or_zero(),
        );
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

/// How far along a camera ray its camera sees: to `far` along the view axis, from where
/// the ray starts at `near` ([`crate::cpu::primary_ray`]).
pub fn camera_t_max(scene: &PreparedScene, ray: &Ray) -> f32 {
    let frame = &scene.frame;
    if frame.far == f32::INFINITY {
        return f32::INFINITY;
    }
    let along_axis = ray.direction.dot(Vec3::from(frame.forward));
    (frame.far - frame.near) / along_axis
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
        return (c * s.tint * s.coverage, s);
    }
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
        s.coverage * illuminate(scene, s.p, n, s.v, s.offset_normal, &s.terms, seed),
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
    let t_max = camera_t_max(scene, &camera_ray);
    let first_hit = first_seen(scene, &camera_ray, first_hit, t_max, true);
    if first_hit.kind == HitKind::None {
        // What the walk below adds for a camera ray that hits nothing (its weight is
        // one), without setting up its stack.
        return Vec3::ZERO + Vec3::ONE * background(scene, camera_ray.direction);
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
            let hit = traverse::closest_hit(scene, &ray, f32::INFINITY);
            first_seen(scene, &ray, hit, f32::INFINITY, false)
        };
        if hit.kind == HitKind::None {
            color += pending.weight * background(scene, ray.direction);
            continue;
        }
        let (local, s) = local_color(scene, &ray, &hit, vertex_colors, node_seed);
        let material = &s.terms;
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
    let t_max = camera_t_max(scene, ray);
    let hit = first_seen(
        scene,
        ray,
        traverse::closest_hit(scene, ray, t_max),
        t_max,
        true,
    );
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
        return Vec3::from(s.terms.diffuse);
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
