//! Outputs beside the image: known answers on the CPU, and the GPU against the CPU —
//! depth and primitive exactly (to float rounding for depth) except where a neighbouring
//! pixel sees another primitive, the others within 1/255 on the same pixels.

use std::path::Path;

use crate::abi::Aov;
use crate::abi::HitKind;
use crate::cpu::traverse::closest_hit;
use crate::{RenderOptions, prepare};
use glam::Vec3;

fn scene() -> crate::Scene {
    crate::scene::toml::parse(
        r#"
        [camera]
        projection = "orthographic"
        half_height = 2.0
        eye = [0.0, 5.0, 0.0]
        target = [0.0, 0.0, 0.0]
        up = [0.0, 0.0, -1.0]
        width = 64
        height = 64
        [[material]]
        name = "red"
        diffuse = [0.9, 0.1, 0.1]
        [[plane]]
        normal = [0.0, 1.0, 0.0]
        [[sphere]]
        center = [0.0, 1.0, 0.0]
        radius = 1.0
        material = "red"
        [[light]]
        position = [0.0, 1.0, 0.0, 0.0]
        "#,
        Path::new("aov.toml"),
        Path::new("."),
    )
    .unwrap()
}

#[test]
fn known_answers_from_above() {
    // Looking straight down from y = 5: the plane is 5 away, the sphere's top 3 away.
    let prepared = prepare(&scene(), &RenderOptions::default()).unwrap();
    let images: Vec<_> = [
        Aov::Depth,
        Aov::Normal,
        Aov::Primitive,
        Aov::Albedo,
        Aov::Shadow,
    ]
    .map(|aov| (aov, crate::cpu::render_aov(&prepared, aov)))
    .into();
    let at = |aov: Aov, x: u32, y: u32| {
        let (_, image) = images.iter().find(|(a, _)| *a == aov).expect("rendered");
        image.pixel(x, y)
    };
    let centre = (32, 32);
    // The pixel centre is 1/32 of a unit off the sphere's axis.
    assert!((at(Aov::Depth, centre.0, centre.1).x - 3.0).abs() < 1e-3);
    assert!((at(Aov::Depth, 1, 1).x - 5.0).abs() < 1e-5);
    assert!((at(Aov::Normal, centre.0, centre.1) - Vec3::Y).length() < 0.05);
    assert_eq!(at(Aov::Normal, 1, 1), Vec3::Y);
    assert_eq!(
        at(Aov::Primitive, centre.0, centre.1),
        Vec3::new(HitKind::Sphere.code() as f32, 0.0, 0.0)
    );
    assert_eq!(
        at(Aov::Primitive, 1, 1),
        Vec3::new(HitKind::Plane.code() as f32, 0.0, 0.0)
    );
    assert_eq!(
        at(Aov::Albedo, centre.0, centre.1),
        Vec3::new(0.9, 0.1, 0.1)
    );
    assert_eq!(at(Aov::Albedo, 1, 1), Vec3::splat(0.8));
    // The light shines straight down: all that is seen from above is lit.
    assert_eq!(at(Aov::Shadow, centre.0, centre.1), Vec3::ONE);
    assert_eq!(at(Aov::Shadow, 1, 1), Vec3::ONE);
    // With the light low in the +x direction, the plane beside the sphere on -x is dark.
    let mut low = scene();
    low.lights[0].kind = crate::scene::LightKind::Directional {
        direction: Vec3::new(1.0, 0.3, 0.0).normalize(),
    };
    let prepared = prepare(&low, &RenderOptions::default()).unwrap();
    let ray = crate::cpu::primary_ray(&prepared, 12, 32, 0.5, 0.5);
    assert_eq!(
        closest_hit(&prepared, &ray, f32::INFINITY).kind,
        HitKind::Plane
    );
    assert_eq!(
        crate::cpu::render_aov(&prepared, Aov::Shadow).pixel(12, 32),
        Vec3::ZERO
    );
}

#[test]
fn gpu_aovs_match_the_cpu() {
    let Some(mut gpu) = crate::test_support::validated_gpu_renderer("the GPU AOV test") else {
        return;
    };
    let default = crate::scene::builtin::default_scene().unwrap();
    let options = RenderOptions {
        width: Some(160),
        height: Some(90),
        ..RenderOptions::default()
    };
    let prepared = prepare(&default, &options).unwrap();
    let primitive = crate::cpu::render_aov(&prepared, Aov::Primitive);
    let (w, h) = (prepared.width() as i64, prepared.height() as i64);
    let interior = |i: usize| {
        let (x, y) = (i as i64 % w, i as i64 / w);
        (-1..=1).all(|dy| {
            (-1..=1).all(|dx| {
                let (nx, ny) = ((x + dx).clamp(0, w - 1), (y + dy).clamp(0, h - 1));
                primitive.pixels[(ny * w + nx) as usize] == primitive.pixels[i]
            })
        })
    };
    // Every output from one upload of the scene, the last one also on its own.
    let aovs = [
        Aov::Depth,
        Aov::Primitive,
        Aov::Normal,
        Aov::Albedo,
        Aov::Shadow,
    ];
    let mut on_gpu: Vec<_> = gpu
        .render_aovs(&prepared, &aovs)
        .unwrap()
        .into_iter()
        .map(|(image, _)| image)
        .collect();
    assert_eq!(on_gpu.len(), aovs.len());
    let (alone, _) = gpu.render_aov(&prepared, Aov::Shadow).unwrap();
    assert_eq!(alone.pixels, on_gpu[4].pixels);
    for ((aov, tolerance), on_gpu) in [
        (Aov::Depth, 1e-4),
        (Aov::Primitive, 0.0),
        (Aov::Normal, 1.0 / 255.0),
        (Aov::Albedo, 1.0 / 255.0),
    ]
    .into_iter()
    .zip(&on_gpu)
    {
        let rendered;
        let cpu = if aov == Aov::Primitive {
            &primitive
        } else {
            rendered = crate::cpu::render_aov(&prepared, aov);
            &rendered
        };
        let mut edge_differences = 0;
        for (i, (g, c)) in on_gpu.pixels.iter().zip(&cpu.pixels).enumerate() {
            let scale = if aov == Aov::Depth { c.x.max(1.0) } else { 1.0 };
            if (*g - *c).abs().max_element() > tolerance * scale {
                assert!(!interior(i), "AOV {aov:?}, pixel {i}: GPU {g}, CPU {c}");
                edge_differences += 1;
            }
        }
        assert!(
            edge_differences as f64 <= 0.001 * cpu.pixels.len() as f64,
            "AOV {aov:?}"
        );
    }
    // Shadow visibility may flip along shadow edges: the same bar as the image.
    let cpu = crate::cpu::render_aov(&prepared, Aov::Shadow);
    let on_gpu = on_gpu.pop().unwrap();
    let c = crate::compare::compare(&on_gpu, &cpu, false, &[2, 8]);
    assert!(
        c.fraction_over(2) <= 0.001 && c.fraction_over(8) <= 0.0001,
        "{c:?}"
    );
    crate::test_support::assert_no_validation_messages("gpu_aovs_match_the_cpu");
}
