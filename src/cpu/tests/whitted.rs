//! Whitted ray tracing: invariants with answers known from optics, independent of the
//! renderer's own code paths. Images are compared at 8 bits per channel.

use std::path::Path;

use crate::abi::GpuMaterial;
use crate::compare::compare;
use crate::cpu::shading;
use crate::scene::Scene;
use crate::{Image, PreparedScene, RenderOptions, prepare};
use glam::Vec3;

fn parse(text: &str) -> Scene {
    crate::scene::toml::parse(text, Path::new("whitted.toml"), Path::new("."))
        .unwrap_or_else(|e| panic!("{e}"))
}

/// `scene` prepared at 160 × 120 with `options`.
fn prepared(scene: &Scene, options: RenderOptions) -> PreparedScene {
    let options = RenderOptions {
        width: Some(160),
        height: Some(120),
        ..options
    };
    prepare(scene, &options).unwrap()
}

fn render(scene: &Scene, options: RenderOptions) -> Image {
    crate::cpu::render(&prepared(scene, options), &|_| {}).0
}

const OBJECTS: &str = r#"
    [camera]
    eye = [0.0, 2.0, 6.0]
    target = [0.0, 0.7, 0.0]
    [[material]]
    name = "red"
    diffuse = [0.8, 0.2, 0.1]
    specular = [0.5, 0.5, 0.5]
    shininess = 20.0
    [[plane]]
    normal = [0.0, 1.0, 0.0]
    [[sphere]]
    center = [1.2, 0.8, -1.0]
    radius = 0.8
    material = "red"
    [[light]]
    position = [3.0, 5.0, 4.0, 1.0]
"#;

#[test]
fn a_clear_sphere_of_ior_1_is_invisible() {
    let without = parse(OBJECTS);
    let with = parse(&format!(
        r#"{OBJECTS}
        [[material]]
        name = "nothing"
        ambient = [0.0, 0.0, 0.0]
        diffuse = [0.0, 0.0, 0.0]
        transparency = [1.0, 1.0, 1.0]
        ior = 1.0
        [[sphere]]
        center = [-0.5, 1.0, 0.5]
        radius = 0.9
        material = "nothing"
        "#
    ));
    let a = render(&without, RenderOptions::default());
    let b = render(&with, RenderOptions::default());
    let c = compare(&a, &b, false, &[2, 8]);
    assert!(
        c.fraction_over(2) <= 0.001 && c.fraction_over(8) <= 0.0001,
        "the invisible sphere shows: {c:?}"
    );
}

#[test]
fn a_perfect_mirror_doubles_the_scene() {
    // Scene A: a mirror x = 0 (normal +x, black local terms) and a sphere at x = +2 lit
    // from the +x side. Scene B: no mirror; the sphere and the light mirrored to x < 0.
    // A camera ray that meets the mirror in A continues in B along the mirror image of
    // its reflected ray, so every such pixel must look the same in both.
    let sphere = |x: f32, light_x: f32| {
        format!(
            r#"
            [camera]
            eye = [5.0, 0.5, 6.0]
            target = [0.0, 0.0, 0.0]
            [render]
            global_ambient = [0.1, 0.1, 0.1]
            [[material]]
            name = "blue"
            diffuse = [0.2, 0.3, 0.9]
            specular = [0.6, 0.6, 0.6]
            shininess = 30.0
            [[sphere]]
            center = [{x}, 0.3, -1.0]
            radius = 1.0
            material = "blue"
            [[light]]
            position = [{light_x}, 1.0, 0.5, 0.0]
            "#
        )
    };
    let a = parse(&format!(
        r#"{}
        [[material]]
        name = "mirror"
        ambient = [0.0, 0.0, 0.0]
        diffuse = [0.0, 0.0, 0.0]
        reflectivity = [1.0, 1.0, 1.0]
        [[plane]]
        normal = [1.0, 0.0, 0.0]
        material = "mirror"
        "#,
        sphere(2.0, 1.0)
    ));
    let b = parse(&sphere(-2.0, -1.0));
    let options = RenderOptions {
        max_depth: Some(1),
        ..RenderOptions::default()
    };
    let prepared = prepared(&a, options);
    let image_a = crate::cpu::render(&prepared, &|_| {}).0;
    let image_b = render(&b, options);
    let mut compared = 0;
    let mut mirrored_sphere_pixels = 0;
    for y in 0..prepared.height() {
        for x in 0..prepared.width() {
            let ray = crate::cpu::primary_ray(&prepared, x, y, 0.5, 0.5);
            let hit = crate::cpu::traverse::closest_hit(&prepared, &ray, f32::INFINITY);
            if hit.kind != crate::abi::HitKind::Plane {
                continue;
            }
            let (pa, pb) = (image_a.pixel(x, y), image_b.pixel(x, y));
            let level = |c: f32| crate::image_io::quantize(c, false) as i32;
            for c in 0..3 {
                assert!(
                    (level(pa[c]) - level(pb[c])).abs() <= 1,
                    "pixel ({x}, {y}): mirror {pa} against mirrored scene {pb}"
                );
            }
            compared += 1;
            mirrored_sphere_pixels += (pb.max_element() > 0.05) as usize;
        }
    }
    assert!(
        compared > 1000 && mirrored_sphere_pixels > 200,
        "{compared} {mirrored_sphere_pixels}"
    );
}

fn glass(fresnel: bool) -> GpuMaterial {
    GpuMaterial {
        ior: 1.5,
        fresnel: fresnel as u32,
        transparency: [1.0; 3],
        ..GpuMaterial::default()
    }
}

#[test]
fn a_grazing_ray_leaving_glass_is_totally_reflected() {
    // Inside glass (ior 1.5) the critical angle is asin(1/1.5) = 41.8°; at 60° from the
    // normal Snell's law has no solution.
    let n = Vec3::Y;
    let d = Vec3::new(60f32.to_radians().sin(), -60f32.to_radians().cos(), 0.0);
    for fresnel in [false, true] {
        let (kr, kt, refracted) = shading::split_weights(&glass(fresnel), n, d, false);
        assert!(refracted.is_none());
        assert_eq!(kr, Vec3::ONE);
        assert_eq!(kt, Vec3::ZERO);
    }
    // Below the critical angle (30°) it refracts, bending away from the normal:
    // sin θt = 1.5 sin 30° = 0.75.
    let d = Vec3::new(30f32.to_radians().sin(), -30f32.to_radians().cos(), 0.0);
    let (_, kt, refracted) = shading::split_weights(&glass(false), n, d, false);
    let t = refracted.unwrap().normalize();
    assert!((t.x - 0.75).abs() < 1e-5, "{t}");
    assert_eq!(kt, Vec3::ONE);
}

#[test]
fn fresnel_at_normal_incidence_is_schlicks_r0() {
    // R0 = ((1 − 1.5) / (1 + 1.5))² = 0.04 at normal incidence, entering.
    let (kr, kt, refracted) = shading::split_weights(&glass(true), Vec3::Y, -Vec3::Y, true);
    assert!(
        (kr.x - 0.04).abs() < 1e-6 && (kt.x - 0.96).abs() < 1e-6,
        "{kr} {kt}"
    );
    assert!((refracted.unwrap() + Vec3::Y).length() < 1e-6);
}

#[test]
fn max_depth_0_is_the_local_model_only() {
    // With no ray tree, a mirror is shaded like any surface: the render equals a
    // single-hit evaluation of the model written out here from the public parts.
    let scene = parse(&format!(
        r#"{OBJECTS}
        [[material]]
        name = "mirror"
        diffuse = [0.3, 0.3, 0.3]
        reflectivity = [0.9, 0.9, 0.9]
        [[sphere]]
        center = [-1.0, 1.0, 0.0]
        radius = 1.0
        material = "mirror"
        "#
    ));
    let options = RenderOptions {
        width: Some(80),
        height: Some(60),
        max_depth: Some(0),
        ..RenderOptions::default()
    };
    let prepared = prepare(&scene, &options).unwrap();
    let (image, _) = crate::cpu::render(&prepared, &|_| {});
    for y in 0..60 {
        for x in 0..80 {
            let ray = crate::cpu::primary_ray(&prepared, x, y, 0.5, 0.5);
            let hit = crate::cpu::traverse::closest_hit(&prepared, &ray, f32::INFINITY);
            let expected = if hit.kind == crate::abi::HitKind::None {
                Vec3::from(prepared.frame.background)
            } else {
                let s = shading::surface_at(&prepared, &ray, &hit, &[]);
                let m = &prepared.materials[s.material as usize];
                shading::illuminate(&prepared, s.p, s.n, s.v, s.offset_normal, m, 0)
            };
            assert_eq!(image.pixel(x, y), expected, "pixel ({x}, {y})");
        }
    }
    // And the tree does add something when allowed.
    let deep = render(&scene, RenderOptions::default());
    let shallow = render(
        &scene,
        RenderOptions {
            max_depth: Some(0),
            ..RenderOptions::default()
        },
    );
    assert!(compare(&deep, &shallow, false, &[8]).fraction_over(8) > 0.01);
}

#[test]
fn the_image_is_the_same_whatever_the_thread_count() {
    let scene = crate::scene::builtin::default_scene().unwrap();
    let prepared = prepare(
        &scene,
        &RenderOptions {
            width: Some(200),
            height: Some(120),
            spp: Some(4),
            ..RenderOptions::default()
        },
    )
    .unwrap();
    let images: Vec<Image> = [1, 2, 3]
        .into_iter()
        .map(|threads| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| crate::cpu::render(&prepared, &|_| {}).0)
        })
        .collect();
    assert!(images[0] == images[1] && images[1] == images[2]);

    // Two GPU renders agree bit for bit too, where there is a device.
    if let Ok(mut gpu) = crate::gpu::Renderer::new(&Default::default()) {
        let a = gpu.render(&prepared).unwrap().0;
        let b = gpu.render(&prepared).unwrap().0;
        assert!(a == b, "two GPU renders differ");
    }
}

#[test]
fn material_keys_parse_and_bad_values_are_refused() {
    let scene = parse(
        r#"
        [render]
        max_depth = 3
        [[material]]
        name = "both"
        ambient_and_diffuse = [0.1, 0.2, 0.3]
        [[material]]
        name = "own diffuse wins"
        ambient_and_diffuse = [0.1, 0.2, 0.3]
        diffuse = [0.9, 0.9, 0.9]
        reflectivity = [0.5, 0.4, 0.3]
        transparency = [0.2, 0.2, 0.2, 1.0]
        ior = 1.33
        fresnel = true
        "#,
    );
    assert_eq!(scene.render.max_depth, 3);
    let both = &scene.materials[1];
    assert_eq!(
        (both.ambient, both.diffuse),
        (Vec3::new(0.1, 0.2, 0.3), Vec3::new(0.1, 0.2, 0.3))
    );
    let own = &scene.materials[2];
    assert_eq!(
        (own.ambient, own.diffuse),
        (Vec3::new(0.1, 0.2, 0.3), Vec3::splat(0.9))
    );
    assert_eq!(own.reflectivity, Vec3::new(0.5, 0.4, 0.3));
    assert_eq!(own.transparency, Vec3::splat(0.2));
    assert_eq!((own.ior, own.fresnel), (1.33, true));

    for (text, expected) in [
        (
            "[[material]]\nname = \"m\"\nior = 0.0",
            "ior 0 must be positive",
        ),
        (
            "[[material]]\nname = \"m\"\ntransparency = [-0.1, 0.0, 0.0]",
            "must not be negative",
        ),
        ("[render]\nmax_depth = 17", "max_depth 17 is more than 16"),
    ] {
        let error = crate::scene::toml::parse(text, Path::new("bad.toml"), Path::new("."))
            .unwrap_err()
            .to_string();
        assert!(
            error.starts_with("bad.toml: ") && error.contains(expected),
            "{error}"
        );
    }
}
