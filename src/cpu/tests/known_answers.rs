//! Known answers for the illumination model of `src/cpu/shading.rs`'s module doc:
//!
//! ```text
//! emission + ambient_m·global_ambient
//!   + Σ_i att_i·spot_i·(ambient_m·ambient_i
//!        + vis_i·[max(N·L, 0)·diffuse_m·diffuse_i + f_i·spec_i·specular_m·specular_i])
//! ```
//!
//! Each scene is small enough that the hit point, normal, light and view vectors of a
//! pixel follow in closed form. The tests trace their own rays (in f64, from the camera
//! model documented on `GpuFrame`), intersect spheres, planes and triangles analytically
//! and evaluate the formula term by term; nothing in `crate::cpu::shading` is called.
//!
//! Metric: a pixel matches when every channel is within 1/255 of the expected linear
//! value. Pixels within a small margin of a discontinuity (a silhouette, a shadow or cone
//! edge, a terminator) are skipped, since f32 and f64 may put them on different sides.

use std::collections::HashMap;

use crate::abi::HitKind;
use crate::cpu::traverse::closest_hit;
use crate::image_io::Image;
use crate::{PreparedScene, RenderOptions};
use glam::{DVec3, Vec3};

const TOLERANCE: f64 = 1.0 / 255.0;

fn prepare(text: &str) -> PreparedScene {
    crate::prepare(
        &crate::test_support::toml_scene(text),
        &RenderOptions::default(),
    )
    .expect("prepare")
}

fn render(text: &str) -> (PreparedScene, Image) {
    let prepared = prepare(text);
    let (image, _) = crate::cpu::render(&prepared, &|_| {});
    (prepared, image)
}

fn d(v: Vec3) -> DVec3 {
    v.as_dvec3()
}

fn assert_close(what: &str, actual: Vec3, expected: DVec3) {
    let error = (d(actual) - expected).abs().max_element();
    assert!(
        error <= TOLERANCE,
        "{what}: got {actual:?}, expected {expected:?} (error {error:.5} > 1/255)"
    );
}

/// The camera of `GpuFrame`'s documentation, in f64: `forward` toward the target,
/// `right = forward × up`, `up' = right × forward`, scaled by the half extent of the
/// image plane (`tan(fov/2)` or `half_height`, times the aspect ratio for `right`).
struct Camera {
    eye: DVec3,
    forward: DVec3,
    right: DVec3,
    up: DVec3,
    orthographic: bool,
    width: u32,
    height: u32,
}

enum Lens {
    Perspective { fov_y_deg: f64 },
    Orthographic { half_height: f64 },
}

impl Camera {
    fn new(eye: [f64; 3], target: [f64; 3], up: [f64; 3], lens: Lens, size: (u32, u32)) -> Self {
        let eye = DVec3::from(eye);
        let forward = (DVec3::from(target) - eye).normalize();
        let right = forward.cross(DVec3::from(up)).normalize();
        let up = right.cross(forward);
        let (half_height, orthographic) = match lens {
            Lens::Perspective { fov_y_deg } => ((0.5 * fov_y_deg.to_radians()).tan(), false),
            Lens::Orthographic { half_height } => (half_height, true),
        };
        let aspect = size.0 as f64 / size.1 as f64;
        Camera {
            eye,
            forward,
            right: right * half_height * aspect,
            up: up * half_height,
            orthographic,
            width: size.0,
            height: size.1,
        }
    }

    /// Origin and unit direction of the ray through the centre of pixel `(x, y)`.
    fn ray(&self, x: u32, y: u32) -> (DVec3, DVec3) {
        let px = 2.0 * (x as f64 + 0.5) / self.width as f64 - 1.0;
        let py = 1.0 - 2.0 * (y as f64 + 0.5) / self.height as f64;
        let offset = px * self.right + py * self.up;
        if self.orthographic {
            (self.eye + offset, self.forward)
        } else {
            (self.eye, (self.forward + offset).normalize())
        }
    }

    fn pixels(&self) -> impl Iterator<Item = (u32, u32)> + '_ {
        (0..self.height).flat_map(move |y| (0..self.width).map(move |x| (x, y)))
    }
}

/// Distance of the ray's line from `center`: below `r` it hits the sphere. Pixels with
/// this close to `r` are on a silhouette.
fn approach(origin: DVec3, dir: DVec3, center: DVec3) -> f64 {
    let oc = origin - center;
    (oc - oc.dot(dir) * dir).length()
}

/// Nearer positive root of `|o + t·dir − c|² = r²`.
fn hit_sphere(origin: DVec3, dir: DVec3, center: DVec3, radius: f64) -> Option<f64> {
    let oc = origin - center;
    let b = oc.dot(dir);
    let disc = b * b - (oc.length_squared() - radius * radius);
    if disc < 0.0 {
        return None;
    }
    let t = -b - disc.sqrt();
    (t > 0.0).then_some(t)
}

/// `t` where the ray meets `dot(n, x) + d = 0`.
fn hit_plane(origin: DVec3, dir: DVec3, normal: DVec3, d: f64) -> Option<f64> {
    let t = -(normal.dot(origin) + d) / normal.dot(dir);
    (t > 0.0 && t.is_finite()).then_some(t)
}

/// An OpenGL material.
#[derive(Clone, Copy)]
struct Material {
    ambient: DVec3,
    diffuse: DVec3,
    specular: DVec3,
    shininess: f64,
    emission: DVec3,
}

/// One light as seen from a point: unit direction to it, attenuation × spot factor,
/// whether the shadow ray reaches it, and its three colours.
struct LightAtPoint {
    l: DVec3,
    factor: f64,
    visible: bool,
    ambient: DVec3,
    diffuse: DVec3,
    specular: DVec3,
}

#[derive(Clone, Copy, PartialEq)]
enum Specular {
    Phong,
    Blinn,
}

/// The model of the module doc, term by term.
fn model(
    m: &Material,
    global_ambient: DVec3,
    n: DVec3,
    v: DVec3,
    lights: &[LightAtPoint],
    specular: Specular,
) -> DVec3 {
    let mut color = m.emission + m.ambient * global_ambient;
    for light in lights {
        let mut term = m.ambient * light.ambient;
        let n_dot_l = n.dot(light.l);
        if n_dot_l > 0.0 && light.visible {
            let base = match specular {
                Specular::Phong => (2.0 * n_dot_l * n - light.l).dot(v),
                Specular::Blinn => n.dot((light.l + v).normalize()),
            }
            .max(0.0);
            // OpenGL: x^0 = 1, 0 included.
            let spec = if m.shininess == 0.0 {
                1.0
            } else {
                base.powf(m.shininess)
            };
            term += n_dot_l * m.diffuse * light.diffuse + spec * m.specular * light.specular;
        }
        color += light.factor * term;
    }
    color
}

fn rgb(r: f64, g: f64, b: f64) -> DVec3 {
    DVec3::new(r, g, b)
}

// ---------------------------------------------------------------------------------------
// A sphere under one directional light.

const SPHERE_MATERIAL: Material = Material {
    ambient: DVec3::new(0.1, 0.2, 0.3),
    diffuse: DVec3::new(0.5, 0.4, 0.3),
    specular: DVec3::new(0.6, 0.5, 0.4),
    shininess: 10.0,
    emission: DVec3::ZERO,
};
const SPHERE_GLOBAL_AMBIENT: DVec3 = DVec3::new(0.2, 0.3, 0.4);

fn sphere_scene(camera: &str, specular_model: &str) -> String {
    format!(
        r#"
{camera}

[render]
global_ambient = [0.2, 0.3, 0.4]
specular_model = "{specular_model}"

[[material]]
name = "m"
ambient = [0.1, 0.2, 0.3]
diffuse = [0.5, 0.4, 0.3]
specular = [0.6, 0.5, 0.4]
shininess = 10.0

[[sphere]]
center = [0.0, 0.0, 0.0]
radius = 1.0
material = "m"

[[light]]
position = [1.0, 0.0, 3.0, 0.0]
ambient = [0.1, 0.1, 0.1]
diffuse = [0.7, 0.8, 0.9]
specular = [1.0, 1.0, 1.0]
"#
    )
}

fn sphere_light() -> LightAtPoint {
    LightAtPoint {
        l: DVec3::new(1.0, 0.0, 3.0).normalize(),
        factor: 1.0,
        visible: true,
        ambient: DVec3::splat(0.1),
        diffuse: rgb(0.7, 0.8, 0.9),
        specular: DVec3::ONE,
    }
}

/// Every pixel whose ray hits the unit sphere away from its silhouette matches the model
/// with `N = p`, `V = −dir`; pixels that miss it show the (black) background.
fn check_sphere_pixels(camera: &Camera, image: &Image, specular: Specular) -> usize {
    let mut checked = 0;
    for (x, y) in camera.pixels() {
        let (origin, dir) = camera.ray(x, y);
        let closest = approach(origin, dir, DVec3::ZERO);
        if closest < 0.95 {
            let t = hit_sphere(origin, dir, DVec3::ZERO, 1.0).expect("hit");
            let n = origin + t * dir;
            let expected = model(
                &SPHERE_MATERIAL,
                SPHERE_GLOBAL_AMBIENT,
                n,
                -dir,
                &[sphere_light()],
                specular,
            );
            assert_close(&format!("pixel ({x}, {y})"), image.pixel(x, y), expected);
            checked += 1;
        } else if closest > 1.05 {
            assert_eq!(image.pixel(x, y), Vec3::ZERO, "pixel ({x}, {y})");
        }
    }
    checked
}

#[test]
fn phong_sphere_directional_light_orthographic() {
    let text = sphere_scene(
        r#"[camera]
eye = [0.0, 0.0, 5.0]
target = [0.0, 0.0, 0.0]
projection = "orthographic"
half_height = 1.25
width = 21
height = 21"#,
        "phong",
    );
    let (_, image) = render(&text);

    // The centre pixel's ray is the z axis: N = V = (0, 0, 1), L = (1, 0, 3)/√10, so
    // N·L = 3/√10 and R·V = 2(N·L)N_z − L_z = 3/√10.
    let n_dot_l = 3.0 / 10f64.sqrt();
    let r_dot_v = n_dot_l;
    let expected = SPHERE_MATERIAL.ambient * SPHERE_GLOBAL_AMBIENT
        + SPHERE_MATERIAL.ambient * 0.1
        + SPHERE_MATERIAL.diffuse * rgb(0.7, 0.8, 0.9) * n_dot_l
        + SPHERE_MATERIAL.specular * r_dot_v.powi(10);
    assert_close("centre pixel", image.pixel(10, 10), expected);
    // The specular term is well above the tolerance, so a wrong exponent would show.
    assert!(0.4 * r_dot_v.powi(10) > 0.1);

    let camera = Camera::new(
        [0.0, 0.0, 5.0],
        [0.0; 3],
        [0.0, 1.0, 0.0],
        Lens::Orthographic { half_height: 1.25 },
        (21, 21),
    );
    assert!(check_sphere_pixels(&camera, &image, Specular::Phong) > 150);
}

#[test]
fn blinn_sphere_directional_light_perspective() {
    let text = sphere_scene(
        r#"[camera]
eye = [0.0, 0.0, 5.0]
target = [0.0, 0.0, 0.0]
fov_y_deg = 30.0
width = 21
height = 21"#,
        "blinn",
    );
    let (_, image) = render(&text);

    // Centre pixel: N = V = (0, 0, 1), H = normalize(L + V) bisects the 18.43° between
    // them, so N·H = cos(atan(1/3) / 2), not the Phong model's R·V = 3/√10.
    let n_dot_l = 3.0 / 10f64.sqrt();
    let n_dot_h = ((1.0f64 / 3.0).atan() / 2.0).cos();
    let expected = SPHERE_MATERIAL.ambient * SPHERE_GLOBAL_AMBIENT
        + SPHERE_MATERIAL.ambient * 0.1
        + SPHERE_MATERIAL.diffuse * rgb(0.7, 0.8, 0.9) * n_dot_l
        + SPHERE_MATERIAL.specular * n_dot_h.powi(10);
    assert_close("centre pixel", image.pixel(10, 10), expected);
    assert!(0.4 * (n_dot_h.powi(10) - n_dot_l.powi(10)) > 0.1);

    let camera = Camera::new(
        [0.0, 0.0, 5.0],
        [0.0; 3],
        [0.0, 1.0, 0.0],
        Lens::Perspective { fov_y_deg: 30.0 },
        (21, 21),
    );
    assert!(check_sphere_pixels(&camera, &image, Specular::Blinn) > 100);
}

// ---------------------------------------------------------------------------------------
// Hard shadows.

#[test]
fn plane_in_and_out_of_a_spheres_shadow() {
    let text = r#"
[camera]
eye = [0.0, 3.0, 8.0]
target = [0.0, 0.0, 0.0]
fov_y_deg = 50.0
width = 49
height = 37

[render]
global_ambient = [0.1, 0.1, 0.1]

[[material]]
name = "floor"
ambient = [0.3, 0.4, 0.5]
diffuse = [0.6, 0.6, 0.6]
specular = [0.3, 0.3, 0.3]
shininess = 5.0

[[plane]]
normal = [0.0, 1.0, 0.0]
d = 0.0
material = "floor"

[[sphere]]
center = [0.0, 1.5, 0.0]
radius = 1.0

[[light]]
position = [0.0, 5.0, 0.0, 1.0]
ambient = [0.2, 0.2, 0.2]
diffuse = [0.8, 0.8, 0.8]
specular = [0.5, 0.5, 0.5]
"#;
    let (_, image) = render(text);
    let camera = Camera::new(
        [0.0, 3.0, 8.0],
        [0.0; 3],
        [0.0, 1.0, 0.0],
        Lens::Perspective { fov_y_deg: 50.0 },
        (49, 37),
    );
    let floor = Material {
        ambient: rgb(0.3, 0.4, 0.5),
        diffuse: DVec3::splat(0.6),
        specular: DVec3::splat(0.3),
        shininess: 5.0,
        emission: DVec3::ZERO,
    };
    let global_ambient = DVec3::splat(0.1);
    let light_position = DVec3::new(0.0, 5.0, 0.0);
    let center = DVec3::new(0.0, 1.5, 0.0);
    // Only the ambient terms: ambient_m·global_ambient + ambient_m·ambient_light.
    let ambient_only = floor.ambient * global_ambient + floor.ambient * 0.2;

    let (mut shadowed, mut lit) = (0, 0);
    let mut nearest_to_origin = (f64::INFINITY, 0, 0);
    for (x, y) in camera.pixels() {
        let (origin, dir) = camera.ray(x, y);
        if approach(origin, dir, center) < 1.05 {
            continue;
        }
        let Some(t) = hit_plane(origin, dir, DVec3::Y, 0.0) else {
            continue;
        };
        let p = origin + t * dir;
        // Closest approach of the segment p → light to the sphere's centre.
        let to_light = light_position - p;
        let s = ((center - p).dot(to_light) / to_light.length_squared()).clamp(0.0, 1.0);
        let miss_distance = (p + s * to_light - center).length();
        if (miss_distance - 1.0).abs() < 0.05 {
            continue;
        }
        let in_shadow = miss_distance < 1.0;
        let expected = if in_shadow {
            shadowed += 1;
            ambient_only
        } else {
            lit += 1;
            let light = LightAtPoint {
                l: to_light.normalize(),
                factor: 1.0,
                visible: true,
                ambient: DVec3::splat(0.2),
                diffuse: DVec3::splat(0.8),
                specular: DVec3::splat(0.5),
            };
            model(
                &floor,
                global_ambient,
                DVec3::Y,
                -dir,
                &[light],
                Specular::Phong,
            )
        };
        assert_close(
            &format!("floor pixel ({x}, {y}) at {p:?}, shadowed: {in_shadow}"),
            image.pixel(x, y),
            expected,
        );
        if p.length() < nearest_to_origin.0 {
            nearest_to_origin = (p.length(), x, y);
        }
    }
    assert!(shadowed > 20 && lit > 200, "{shadowed} shadowed, {lit} lit");

    // The centre pixel looks at the target, the floor point right under the sphere: it
    // gets exactly the ambient terms. A point far out gets the diffuse term too.
    let (distance, x, y) = nearest_to_origin;
    assert!(
        distance < 1e-6 && (x, y) == (24, 18),
        "{distance} at ({x}, {y})"
    );
    assert_close("pixel under the sphere", image.pixel(x, y), ambient_only);
    let far = image.pixel(2, 35);
    assert!(
        d(far).min_element() > ambient_only.max_element() + 0.1,
        "far floor pixel {far:?} should be lit"
    );
}

// ---------------------------------------------------------------------------------------
// GL spot lights.

#[test]
fn spot_cone_edge() {
    let text = r#"
[camera]
eye = [0.0, 10.0, 0.0]
target = [0.0, 0.0, 0.0]
up = [0.0, 0.0, -1.0]
projection = "orthographic"
half_height = 3.0
width = 121
height = 121

[[material]]
name = "floor"
ambient = [0.3, 0.3, 0.3]
diffuse = [0.7, 0.7, 0.7]
specular = [0.2, 0.2, 0.2]
shininess = 4.0

[[plane]]
normal = [0.0, 1.0, 0.0]
material = "floor"

[[light]]
position = [0.0, 4.0, 0.0, 1.0]
spot_direction = [0.0, -1.0, 0.0]
spot_cutoff = 30.0
spot_exponent = 4.0
ambient = [0.5, 0.5, 0.5]
diffuse = [1.0, 1.0, 1.0]
specular = [1.0, 1.0, 1.0]
"#;
    let (_, image) = render(text);
    let camera = Camera::new(
        [0.0, 10.0, 0.0],
        [0.0; 3],
        [0.0, 0.0, -1.0],
        Lens::Orthographic { half_height: 3.0 },
        (121, 121),
    );
    let floor = Material {
        ambient: DVec3::splat(0.3),
        diffuse: DVec3::splat(0.7),
        specular: DVec3::splat(0.2),
        shininess: 4.0,
        emission: DVec3::ZERO,
    };
    // The global ambient is the default 0.2.
    let global_ambient = DVec3::splat(0.2);
    let light_position = DVec3::new(0.0, 4.0, 0.0);
    let axis = -DVec3::Y;
    let outside = floor.ambient * global_ambient;

    let (mut just_inside, mut just_outside) = (0, 0);
    for (x, y) in camera.pixels() {
        let (origin, dir) = camera.ray(x, y);
        let p = origin + hit_plane(origin, dir, DVec3::Y, 0.0).expect("floor") * dir;
        let l = (light_position - p).normalize();
        let angle_deg = (-l).dot(axis).acos().to_degrees();
        if (angle_deg - 30.0).abs() < 0.05 {
            continue;
        }
        let expected = if angle_deg > 30.0 {
            if angle_deg < 31.0 {
                just_outside += 1;
            }
            // No diffuse, no specular and no ambient from the light: the spot factor is 0.
            outside
        } else {
            if angle_deg > 29.0 {
                just_inside += 1;
            }
            let spot = (-l).dot(axis).max(0.0).powf(4.0);
            let light = LightAtPoint {
                l,
                factor: spot,
                visible: true,
                ambient: DVec3::splat(0.5),
                diffuse: DVec3::ONE,
                specular: DVec3::ONE,
            };
            model(
                &floor,
                global_ambient,
                DVec3::Y,
                -dir,
                &[light],
                Specular::Phong,
            )
        };
        assert_close(
            &format!("pixel ({x}, {y}), {angle_deg:.3}° off the axis"),
            image.pixel(x, y),
            expected,
        );
    }
    assert!(just_inside >= 8 && just_outside >= 8);

    // Just inside the cone the factor is cos(30°)^4 = 9/16, far from 0: the edge is a step.
    let edge = floor.ambient * global_ambient
        + 9.0 / 16.0 * (floor.ambient * 0.5 + floor.diffuse * 30f64.to_radians().cos());
    assert!((edge - outside).min_element() > 0.3);
    // The centre pixel sits on the axis: spot factor 1, N = L = V.
    assert_close(
        "centre pixel",
        image.pixel(60, 60),
        outside + floor.ambient * 0.5 + floor.diffuse + floor.specular,
    );
}

// ---------------------------------------------------------------------------------------
// GL attenuation: 1 / (constant + linear·d + quadratic·d²).

fn attenuation_scene(constant: f64, linear: f64, quadratic: f64) -> String {
    format!(
        r#"
[camera]
eye = [0.0, 0.0, 10.0]
target = [0.0, 0.0, 0.0]
projection = "orthographic"
half_height = 2.0
width = 33
height = 33

[[material]]
name = "wall"
ambient = [0.2, 0.2, 0.2]
diffuse = [0.8, 0.8, 0.8]
specular = [0.5, 0.5, 0.5]
shininess = 2.0

[[plane]]
normal = [0.0, 0.0, 1.0]
material = "wall"

# (0, 0, 4) written with w = 2.
[[light]]
position = [0.0, 0.0, 8.0, 2.0]
ambient = [0.3, 0.3, 0.3]
constant_attenuation = {constant:?}
linear_attenuation = {linear:?}
quadratic_attenuation = {quadratic:?}
"#
    )
}

#[test]
fn attenuation_terms_one_at_a_time() {
    let wall = Material {
        ambient: DVec3::splat(0.2),
        diffuse: DVec3::splat(0.8),
        specular: DVec3::splat(0.5),
        shininess: 2.0,
        emission: DVec3::ZERO,
    };
    let camera = Camera::new(
        [0.0, 0.0, 10.0],
        [0.0; 3],
        [0.0, 1.0, 0.0],
        Lens::Orthographic { half_height: 2.0 },
        (33, 33),
    );
    let light_position = DVec3::new(0.0, 0.0, 4.0);
    // (constant, linear, quadratic) and the attenuation at the centre pixel, d = 4.
    let cases = [
        ((2.0, 0.0, 0.0), 1.0 / 2.0),
        ((0.0, 0.5, 0.0), 1.0 / (0.5 * 4.0)),
        ((0.0, 0.0, 0.25), 1.0 / (0.25 * 16.0)),
    ];
    for ((kc, kl, kq), centre_attenuation) in cases {
        let what = format!("kc = {kc}, kl = {kl}, kq = {kq}");
        let (_, image) = render(&attenuation_scene(kc, kl, kq));
        // Centre: N = L = V = +z, so N·L = R·V = 1; the light's colours are GL_LIGHT0's
        // (diffuse and specular 1) with ambient 0.3, the global ambient 0.2.
        let expected = wall.ambient * 0.2
            + centre_attenuation * (wall.ambient * 0.3 + wall.diffuse + wall.specular);
        assert_close(&format!("{what}: centre"), image.pixel(16, 16), expected);

        for (x, y) in camera.pixels() {
            let (origin, dir) = camera.ray(x, y);
            let p = origin + hit_plane(origin, dir, DVec3::Z, 0.0).expect("wall") * dir;
            let distance = (light_position - p).length();
            let light = LightAtPoint {
                l: (light_position - p) / distance,
                factor: 1.0 / (kc + kl * distance + kq * distance * distance),
                visible: true,
                ambient: DVec3::splat(0.3),
                diffuse: DVec3::ONE,
                specular: DVec3::ONE,
            };
            let expected = model(
                &wall,
                DVec3::splat(0.2),
                DVec3::Z,
                -dir,
                &[light],
                Specular::Phong,
            );
            assert_close(
                &format!("{what}: pixel ({x}, {y})"),
                image.pixel(x, y),
                expected,
            );
        }
    }
}

// ---------------------------------------------------------------------------------------
// Shininess 0, defaults and emission.

#[test]
fn shininess_zero_gives_specular_factor_one_where_lit() {
    let text = r#"
[camera]
eye = [0.0, 0.0, 5.0]
projection = "orthographic"
half_height = 1.1
width = 45
height = 45

[render]
global_ambient = [0.5, 0.5, 0.5]

[[material]]
name = "m"
ambient = [0.1, 0.1, 0.1]
diffuse = [0.3, 0.3, 0.3]
specular = [0.5, 0.4, 0.3]
shininess = 0.0

[[sphere]]
center = [0.0, 0.0, 0.0]
radius = 1.0
material = "m"

[[light]]
position = [1.0, 0.0, 0.5, 0.0]
"#;
    let (_, image) = render(text);
    let camera = Camera::new(
        [0.0, 0.0, 5.0],
        [0.0; 3],
        [0.0, 1.0, 0.0],
        Lens::Orthographic { half_height: 1.1 },
        (45, 45),
    );
    let m = Material {
        ambient: DVec3::splat(0.1),
        diffuse: DVec3::splat(0.3),
        specular: rgb(0.5, 0.4, 0.3),
        shininess: 0.0,
        emission: DVec3::ZERO,
    };
    let l = DVec3::new(1.0, 0.0, 0.5).normalize();
    let v = DVec3::Z;
    let (mut lit_facing_away_from_mirror, mut unlit) = (0, 0);
    for (x, y) in camera.pixels() {
        let (origin, dir) = camera.ray(x, y);
        let closest = approach(origin, dir, DVec3::ZERO);
        let Some(t) = hit_sphere(origin, dir, DVec3::ZERO, 1.0) else {
            continue;
        };
        let n = origin + t * dir;
        let n_dot_l = n.dot(l);
        if closest > 0.97 || n_dot_l.abs() < 0.02 {
            continue;
        }
        // Written out: where N·L > 0 the specular factor is exactly 1 (x^0 = 1, even for
        // max(R·V, 0) = 0); where N·L ≤ 0 there is no specular at all.
        let expected = if n_dot_l > 0.0 {
            if (2.0 * n_dot_l * n - l).dot(v) < 0.0 {
                lit_facing_away_from_mirror += 1;
            }
            m.ambient * 0.5 + n_dot_l * m.diffuse + m.specular
        } else {
            unlit += 1;
            m.ambient * 0.5
        };
        assert_close(&format!("pixel ({x}, {y})"), image.pixel(x, y), expected);
    }
    assert!(lit_facing_away_from_mirror >= 10 && unlit >= 100);
}

#[test]
fn emission_global_ambient_and_material_defaults() {
    // No [render]: the global ambient is 0.2. Sphere 0 has OpenGL's default material
    // (ambient 0.2, diffuse 0.8, specular 0); "glow" sets only its emission. The light is
    // GL_LIGHT0: directional along +z, diffuse and specular 1, ambient 0.
    let text = r#"
[camera]
eye = [0.0, 0.0, 5.0]
projection = "orthographic"
half_height = 1.25
width = 41
height = 21

[[material]]
name = "glow"
emission = [0.3, 0.1, 0.0]

[[sphere]]
center = [-1.2, 0.0, 0.0]
radius = 1.0

[[sphere]]
center = [1.2, 0.0, 0.0]
radius = 1.0
material = "glow"

[[light]]
"#;
    let (_, image) = render(text);
    let camera = Camera::new(
        [0.0, 0.0, 5.0],
        [0.0; 3],
        [0.0, 1.0, 0.0],
        Lens::Orthographic { half_height: 1.25 },
        (41, 21),
    );
    let mut checked = [0, 0];
    for (x, y) in camera.pixels() {
        let (origin, dir) = camera.ray(x, y);
        let mut any = false;
        for (i, (cx, emission)) in [(-1.2, DVec3::ZERO), (1.2, rgb(0.3, 0.1, 0.0))]
            .into_iter()
            .enumerate()
        {
            let center = DVec3::new(cx, 0.0, 0.0);
            let closest = approach(origin, dir, center);
            if closest < 1.05 {
                any = true;
                if closest < 0.95 {
                    let t = hit_sphere(origin, dir, center, 1.0).expect("hit");
                    let n = origin + t * dir - center;
                    // 0.2·0.2 + 0.8·N·L with L = +z; no specular.
                    let expected = emission + DVec3::splat(0.2 * 0.2 + 0.8 * n.z);
                    assert_close(
                        &format!("sphere {i}, pixel ({x}, {y})"),
                        image.pixel(x, y),
                        expected,
                    );
                    checked[i] += 1;
                }
            }
        }
        if !any {
            assert_eq!(image.pixel(x, y), Vec3::ZERO, "background at ({x}, {y})");
        }
    }
    assert!(checked[0] > 50 && checked[1] > 50, "{checked:?}");
}

// ---------------------------------------------------------------------------------------
// Two-sided lighting.

fn back_facing_triangle_scene(shading: &str, light_z: f64, render: &str) -> String {
    // The triangle's normals (and winding) face +z; the camera looks at it from −z.
    format!(
        r#"
[camera]
eye = [0.0, 0.0, -5.0]
target = [0.0, 0.0, 0.0]
projection = "orthographic"
half_height = 1.5
width = 15
height = 15

[render]
global_ambient = [0.1, 0.1, 0.1]
{render}

[[material]]
name = "m"
ambient = [0.2, 0.3, 0.4]
diffuse = [0.6, 0.5, 0.4]
specular = [0.4, 0.4, 0.4]
shininess = 8.0

[[mesh]]
positions = [[-6.0, -3.0, 0.0], [6.0, -3.0, 0.0], [0.0, 6.0, 0.0]]
normals = [[0.0, 0.0, 1.0], [0.0, 0.0, 1.0], [0.0, 0.0, 1.0]]
material = "m"
shading = "{shading}"

[[light]]
position = [0.3, 0.2, {light_z:?}, 0.0]
"#
    )
}

#[test]
fn back_face_is_lit_as_if_its_normal_faced_the_viewer() {
    let m = Material {
        ambient: rgb(0.2, 0.3, 0.4),
        diffuse: rgb(0.6, 0.5, 0.4),
        specular: DVec3::splat(0.4),
        shininess: 8.0,
        emission: DVec3::ZERO,
    };
    let ga = DVec3::splat(0.1);
    // Seen from −z the normal used is −z: with the light on the viewer's side, N·L > 0
    // and R·V = N·L (N = V), so the back face gets diffuse and specular.
    let l = DVec3::new(0.3, 0.2, -1.0).normalize();
    let n_dot_l = l.z.abs();
    let lit = m.ambient * ga + n_dot_l * m.diffuse + n_dot_l.powf(8.0) * m.specular;
    assert!(lit.min_element() > 0.5);
    // With the light behind the triangle (on its +z side), the side facing the viewer is
    // not lit: ambient only.
    let unlit = m.ambient * ga;
    for shading in ["flat", "gouraud", "phong"] {
        for (light_z, expected) in [(-1.0, lit), (1.0, unlit)] {
            let (_, image) = render(&back_facing_triangle_scene(shading, light_z, ""));
            for y in 0..15 {
                for x in 0..15 {
                    assert_close(
                        &format!("{shading}, light z {light_z}, pixel ({x}, {y})"),
                        image.pixel(x, y),
                        expected,
                    );
                }
            }
        }
    }
}

#[test]
fn without_two_side_a_back_face_is_lit_with_its_front_normal() {
    // GL_LIGHT_MODEL_TWO_SIDE false, as OpenGL's default: the face seen from −z is lit
    // with its +z normal. With the light on the viewer's side N·L < 0: ambient only. With
    // the light behind it (no shadow rays, which the triangle itself would stop, as in
    // OpenGL) N·L = L_z lights it, while R·V = −R_z < 0 leaves no highlight.
    let m = Material {
        ambient: rgb(0.2, 0.3, 0.4),
        diffuse: rgb(0.6, 0.5, 0.4),
        specular: DVec3::splat(0.4),
        shininess: 8.0,
        emission: DVec3::ZERO,
    };
    let ga = DVec3::splat(0.1);
    let l = DVec3::new(0.3, 0.2, 1.0).normalize();
    let unlit = m.ambient * ga;
    let lit_from_behind = m.ambient * ga + l.z * m.diffuse;
    assert!(
        2.0 * l.z * l.z - l.z > 0.0,
        "R_z > 0: no highlight toward −z"
    );
    for shading in ["flat", "gouraud", "phong"] {
        for (light_z, expected) in [(-1.0, unlit), (1.0, lit_from_behind)] {
            let scene =
                back_facing_triangle_scene(shading, light_z, "two_side = false\nshadows = false");
            let (_, image) = render(&scene);
            for y in 0..15 {
                for x in 0..15 {
                    assert_close(
                        &format!("one-sided {shading}, light z {light_z}, pixel ({x}, {y})"),
                        image.pixel(x, y),
                        expected,
                    );
                }
            }
        }
    }
}

/// A plane facing a perspective camera under a directional light from the camera's side,
/// specular only.
fn specular_plane_scene(local_viewer: bool) -> String {
    format!(
        r#"
[camera]
eye = [0.0, 0.0, 4.0]
target = [0.0, 0.0, 0.0]
fov_y_deg = 70.0
width = 24
height = 18

[render]
global_ambient = [0.0, 0.0, 0.0]
local_viewer = {local_viewer}

[[material]]
name = "m"
ambient = [0.0, 0.0, 0.0]
diffuse = [0.0, 0.0, 0.0]
specular = [0.9, 0.8, 0.7]
shininess = 20.0

[[plane]]
normal = [0.0, 0.0, 1.0]
material = "m"

[[light]]
position = [0.0, 0.0, 1.0, 0.0]
"#
    )
}

#[test]
fn the_local_viewer_sees_the_highlight_move_and_the_infinite_one_does_not() {
    // L = N = (0, 0, 1), so R = (0, 0, 1). A viewer at infinity has V = −forward = R at
    // every pixel: R·V = 1 and the plane is the specular colour throughout. A local
    // viewer has V = normalize(eye − p), so R·V = V_z falls off from the centre.
    let specular = rgb(0.9, 0.8, 0.7);
    let camera = Camera::new(
        [0.0, 0.0, 4.0],
        [0.0; 3],
        [0.0, 1.0, 0.0],
        Lens::Perspective { fov_y_deg: 70.0 },
        (24, 18),
    );
    for local_viewer in [false, true] {
        let (_, image) = render(&specular_plane_scene(local_viewer));
        let mut darkest = f64::INFINITY;
        for (x, y) in camera.pixels() {
            let (origin, dir) = camera.ray(x, y);
            let t = hit_plane(origin, dir, DVec3::Z, 0.0).expect("every ray meets the plane");
            let v = if local_viewer { -dir } else { -camera.forward };
            let r_dot_v = DVec3::Z.dot(v);
            let expected = specular * r_dot_v.powf(20.0);
            darkest = darkest.min(expected.x);
            assert!((origin + t * dir).z.abs() < 1e-9);
            assert_close(
                &format!("local_viewer = {local_viewer}, pixel ({x}, {y})"),
                image.pixel(x, y),
                expected,
            );
        }
        // The two settings differ by far more than the tolerance at the corners.
        if local_viewer {
            assert!(darkest < 0.5 * specular.x, "darkest {darkest}");
        } else {
            assert!(darkest > specular.x - 1e-9);
        }
    }
}

// ---------------------------------------------------------------------------------------
// Flat and Gouraud shading.

#[test]
fn flat_shading_gives_one_colour_per_triangle() {
    // A perspective camera and an attenuated point light, so that where the model is
    // evaluated (the centroid) matters as well as which normal is used (the face's).
    let text = r#"
[camera]
eye = [0.0, 0.0, 5.0]
fov_y_deg = 30.0
width = 48
height = 48

[[material]]
name = "m"
ambient = [0.2, 0.1, 0.1]
diffuse = [0.7, 0.5, 0.3]
specular = [0.5, 0.5, 0.5]
shininess = 12.0

[[mesh]]
uv_sphere = { center = [0.0, 0.0, 0.0], radius = 1.0, slices = 12, stacks = 8 }
material = "m"
shading = "flat"

[[light]]
position = [1.0, 1.5, 2.0, 1.0]
linear_attenuation = 0.5
"#;
    let (prepared, image) = render(text);
    let m = Material {
        ambient: rgb(0.2, 0.1, 0.1),
        diffuse: rgb(0.7, 0.5, 0.3),
        specular: DVec3::splat(0.5),
        shininess: 12.0,
        emission: DVec3::ZERO,
    };
    let eye = DVec3::new(0.0, 0.0, 5.0);
    let light_position = DVec3::new(1.0, 1.5, 2.0);

    let mut colour_of: HashMap<u32, Vec3> = HashMap::new();
    for y in 0..48 {
        for x in 0..48 {
            let ray = crate::cpu::primary_ray(&prepared, x, y, 0.5, 0.5);
            let hit = closest_hit(&prepared, &ray, f32::INFINITY);
            if hit.kind != HitKind::Triangle {
                continue;
            }
            let colour = image.pixel(x, y);
            let first = *colour_of.entry(hit.index).or_insert(colour);
            assert_eq!(colour, first, "triangle {} at ({x}, {y})", hit.index);
        }
    }
    assert!(colour_of.len() > 40, "{} triangles seen", colour_of.len());

    // Each colour is the model at the triangle's centroid with its face normal (toward
    // the viewer), viewed from the eye and lit from the light as seen from the centroid.
    // The mesh is convex, so a face that sees the light is not shadowed.
    for (&index, &colour) in &colour_of {
        let tri = &prepared.triangles[index as usize];
        let [a, b, c] = [tri.v0, tri.v1, tri.v2].map(|p| d(Vec3::from(p)));
        let centroid = (a + b + c) / 3.0;
        let v = (eye - centroid).normalize();
        let mut n = (b - a).cross(c - a).normalize();
        if n.dot(v) < 0.0 {
            n = -n;
        }
        let distance = (light_position - centroid).length();
        let light = LightAtPoint {
            l: (light_position - centroid) / distance,
            factor: 1.0 / (1.0 + 0.5 * distance),
            visible: true,
            ambient: DVec3::ZERO,
            diffuse: DVec3::ONE,
            specular: DVec3::ONE,
        };
        let expected = model(&m, DVec3::splat(0.2), n, v, &[light], Specular::Phong);
        assert_close(&format!("triangle {index}"), colour, expected);
    }
    let mut distinct: Vec<[u32; 3]> = colour_of
        .values()
        .map(|c| c.to_array().map(f32::to_bits))
        .collect();
    distinct.sort();
    distinct.dedup();
    assert!(distinct.len() > 20, "{} distinct colours", distinct.len());
}

const GOURAUD_POSITIONS: [[f64; 3]; 3] = [[-2.0, -1.5, 0.0], [2.0, -1.5, 0.0], [0.0, 2.0, 0.0]];
// Vertex 0's normal is close to the bisector of L and V there (a strong highlight);
// the other two are not.
const GOURAUD_NORMALS: [[f64; 3]; 3] = [[0.2, 0.14, 1.0], [-0.6, -0.4, 1.0], [0.4, 0.5, 1.0]];
const GOURAUD_EYE: [f64; 3] = [0.0, 0.0, 6.0];

fn gouraud_scene() -> String {
    let list = |v: [[f64; 3]; 3]| {
        let items: Vec<String> = v
            .iter()
            .map(|p| format!("[{:?}, {:?}, {:?}]", p[0], p[1], p[2]))
            .collect();
        format!("[{}]", items.join(", "))
    };
    format!(
        r#"
[camera]
eye = [0.0, 0.0, 6.0]
target = [0.0, 0.0, 0.0]
fov_y_deg = 40.0
width = 41
height = 41

[render]
shadows = false
global_ambient = [0.1, 0.1, 0.1]

[[material]]
name = "m"
ambient = [0.3, 0.2, 0.1]
diffuse = [0.5, 0.6, 0.7]
specular = [0.8, 0.8, 0.8]
shininess = 6.0

[[mesh]]
positions = {}
normals = {}
material = "m"
shading = "gouraud"

[[light]]
position = [0.1, 0.05, 1.0, 0.0]
ambient = [0.1, 0.1, 0.1]
diffuse = [0.9, 0.8, 0.7]
specular = [1.0, 1.0, 1.0]
"#,
        list(GOURAUD_POSITIONS),
        list(GOURAUD_NORMALS)
    )
}

/// The model at vertex `i` with its normal `n` (front) or `−n` (back), viewed from the eye.
fn gouraud_vertex_colour(i: usize, back: bool) -> DVec3 {
    let m = Material {
        ambient: rgb(0.3, 0.2, 0.1),
        diffuse: rgb(0.5, 0.6, 0.7),
        specular: DVec3::splat(0.8),
        shininess: 6.0,
        emission: DVec3::ZERO,
    };
    let p = DVec3::from(GOURAUD_POSITIONS[i]);
    let mut n = DVec3::from(GOURAUD_NORMALS[i]).normalize();
    if back {
        n = -n;
    }
    let v = (DVec3::from(GOURAUD_EYE) - p).normalize();
    let light = LightAtPoint {
        l: DVec3::new(0.1, 0.05, 1.0).normalize(),
        factor: 1.0,
        visible: true,
        ambient: DVec3::splat(0.1),
        diffuse: rgb(0.9, 0.8, 0.7),
        specular: DVec3::ONE,
    };
    model(&m, DVec3::splat(0.1), n, v, &[light], Specular::Phong)
}

#[test]
fn gouraud_vertex_colours_are_the_model_at_the_vertices() {
    let prepared = prepare(&gouraud_scene());
    let colours = crate::cpu::vertex_pass(&prepared);
    assert_eq!(colours.len(), 3);
    for (i, [front, back]) in colours.iter().enumerate() {
        let expected_front = gouraud_vertex_colour(i, false);
        assert_close(&format!("vertex {i} front"), *front, expected_front);
        assert_close(
            &format!("vertex {i} back"),
            *back,
            gouraud_vertex_colour(i, true),
        );
        // The normals differ enough that the three front colours are far apart.
        for j in 0..i {
            let other = gouraud_vertex_colour(j, false);
            assert!((expected_front - other).abs().max_element() > 0.05);
        }
    }
    // Vertex 0's highlight: a specular term well above the tolerance is in play.
    assert!(gouraud_vertex_colour(0, false).min_element() > 1.0);
}

#[test]
fn gouraud_pixels_are_the_barycentric_mix_of_vertex_colours() {
    let (_, image) = render(&gouraud_scene());
    let camera = Camera::new(
        GOURAUD_EYE,
        [0.0; 3],
        [0.0, 1.0, 0.0],
        Lens::Perspective { fov_y_deg: 40.0 },
        (41, 41),
    );
    let [a, b, c] = GOURAUD_POSITIONS.map(DVec3::from);
    let vertex_colours = [0, 1, 2].map(|i| gouraud_vertex_colour(i, false));
    let area = |p: DVec3, q: DVec3, r: DVec3| (q - p).cross(r - p).z;
    let total = area(a, b, c);

    let mut inside = 0;
    // Per vertex: the largest weight any pixel gives it, and that pixel.
    let mut best = [(0.0, 0, 0); 3];
    for (x, y) in camera.pixels() {
        let (origin, dir) = camera.ray(x, y);
        let p = origin + hit_plane(origin, dir, DVec3::Z, 0.0).expect("z = 0") * dir;
        let weights = [
            area(p, b, c) / total,
            area(a, p, c) / total,
            area(a, b, p) / total,
        ];
        if weights.iter().any(|&w| w < 0.01) {
            continue;
        }
        inside += 1;
        let expected: DVec3 = (0..3).map(|i| weights[i] * vertex_colours[i]).sum();
        assert_close(
            &format!("pixel ({x}, {y}), weights {weights:?}"),
            image.pixel(x, y),
            expected,
        );
        for i in 0..3 {
            if weights[i] > best[i].0 {
                best[i] = (weights[i], x, y);
            }
        }
    }
    assert!(inside > 300, "{inside} pixels inside");

    // The pixel nearest each vertex is within (1 − w) of the spread of the colours from
    // that vertex's own colour.
    for (i, &(w, x, y)) in best.iter().enumerate() {
        assert!(w > 0.85, "vertex {i}: nearest pixel has weight {w}");
        let spread = (0..3)
            .map(|j| (vertex_colours[j] - vertex_colours[i]).abs().max_element())
            .fold(0.0, f64::max);
        let error = (d(image.pixel(x, y)) - vertex_colours[i])
            .abs()
            .max_element();
        assert!(
            error <= (1.0 - w) * spread + TOLERANCE,
            "vertex {i}: pixel ({x}, {y}) is {error} away from its colour"
        );
    }
}
