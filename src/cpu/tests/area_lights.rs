//! Area lights: a tiny one is a point light, a half-hidden one lights half, and bad
//! definitions are refused. The soft shadows' agreement between backends is in
//! gpu_vs_cpu.rs.

use std::path::Path;

use crate::{RenderOptions, prepare};
use glam::Vec3;

fn parse(text: &str) -> Result<crate::Scene, String> {
    crate::scene::toml::parse(text, Path::new("area.toml"), Path::new("."))
        .map_err(|e| e.to_string())
}

/// The colour of the floor point `x` on the x axis, seen straight from above.
fn floor_colour(lights: &str, extra: &str, x: f32) -> Vec3 {
    let scene = parse(&format!(
        r#"
        [camera]
        projection = "orthographic"
        half_height = 0.01
        eye = [{x}, 1.0, 0.0]
        target = [{x}, 0.0, 0.0]
        up = [0.0, 0.0, -1.0]
        width = 1
        height = 1
        [render]
        global_ambient = [0.0, 0.0, 0.0]
        [[material]]
        name = "floor"
        ambient = [0.0, 0.0, 0.0]
        diffuse = [1.0, 1.0, 1.0]
        [[plane]]
        normal = [0.0, 1.0, 0.0]
        material = "floor"
        {lights}
        {extra}
        "#
    ))
    .unwrap();
    let prepared = prepare(&scene, &RenderOptions::default()).unwrap();
    crate::cpu::render(&prepared, &|_| {}).0.pixel(0, 0)
}

#[test]
fn a_tiny_rect_light_is_a_point_light() {
    let area = r#"
        [[area_light]]
        shape = "rect"
        corner = [-0.005, 4.0, -0.005]
        edge_u = [0.01, 0.0, 0.0]
        edge_v = [0.0, 0.0, 0.01]
        samples = 16
        quadratic_attenuation = 0.1
    "#;
    let point = r#"
        [[light]]
        position = [0.0, 4.0, 0.0, 1.0]
        quadratic_attenuation = 0.1
    "#;
    for x in [0.0, 1.0, 3.0] {
        let (a, p) = (floor_colour(area, "", x), floor_colour(point, "", x));
        assert!(
            (a - p).abs().max_element() < 1e-3,
            "x = {x}: area {a}, point {p}"
        );
        assert!(p.x > 0.05);
    }
}

#[test]
fn a_half_hidden_rect_light_lights_half() {
    // A 2 × 2 light at height 4 over the origin; an opaque sheet at height 2 covers x < 0.
    // From the origin, exactly the light's half with x < 0 is hidden (the rays to it
    // cross the sheet at x/2 < 0): two of its four columns of samples.
    let light = r#"
        [[area_light]]
        shape = "rect"
        corner = [-1.0, 4.0, -1.0]
        edge_u = [2.0, 0.0, 0.0]
        edge_v = [0.0, 0.0, 2.0]
        samples = 64
    "#;
    let sheet = r#"
        [[mesh]]
        positions = [[-20.0, 2.0, -20.0], [0.0, 2.0, -20.0], [0.0, 2.0, 20.0], [-20.0, 2.0, 20.0]]
        indices = [[0, 1, 2], [0, 2, 3]]
    "#;
    let open = floor_colour(light, "", 0.0);
    let half = floor_colour(light, sheet, 0.0);
    let ratio = half.x / open.x;
    assert!((ratio - 0.5).abs() < 0.05, "lit share {ratio}");
    // Far into the sheet's shadow nothing of the light arrives; far from it all does.
    assert_eq!(floor_colour(light, sheet, -6.0), Vec3::ZERO);
    let lit = floor_colour(light, sheet, 6.0);
    assert_eq!(lit, floor_colour(light, "", 6.0));
}

#[test]
fn soft_shadows_are_deterministic() {
    let light = r#"
        [[area_light]]
        shape = "sphere"
        center = [0.5, 3.0, 0.0]
        radius = 0.8
        samples = 9
        [[sphere]]
        center = [0.0, 1.0, 0.0]
        radius = 0.5
    "#;
    let a: Vec<Vec3> = (0..20)
        .map(|i| floor_colour(light, "", -1.0 + 0.1 * i as f32))
        .collect();
    let b: Vec<Vec3> = (0..20)
        .map(|i| floor_colour(light, "", -1.0 + 0.1 * i as f32))
        .collect();
    assert_eq!(a, b);
    // A penumbra: some points neither fully lit nor fully dark.
    let max = a.iter().map(|c| c.x).fold(0.0, f32::max);
    assert!(
        a.iter().any(|c| c.x > 0.1 * max && c.x < 0.9 * max),
        "{a:?}"
    );
}

#[test]
fn bad_area_lights_are_refused() {
    for (light, expected) in [
        (
            "shape = \"rect\"\ncorner = [0, 1, 0]\nedge_u = [1, 0, 0]",
            "needs corner, edge_u and edge_v",
        ),
        (
            "shape = \"rect\"\ncorner = [0, 1, 0]\nedge_u = [1, 0, 0]\nedge_v = [2, 0, 0]",
            "parallel",
        ),
        (
            "shape = \"sphere\"\ncenter = [0, 1, 0]\nradius = 0.0",
            "radius 0 must be positive",
        ),
        (
            "shape = \"sphere\"\ncenter = [0, 1, 0]\nradius = 1.0\nsamples = 0",
            "samples 0",
        ),
        ("shape = \"disk\"\ncenter = [0, 1, 0]", "unknown variant"),
    ] {
        let error = parse(&format!("[[area_light]]\n{light}\n")).unwrap_err();
        assert!(
            error.starts_with("area.toml: ") && error.contains(expected),
            "{error}"
        );
    }
}
