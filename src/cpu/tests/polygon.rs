//! `[[polygon]]`: the triangulated polygon is hit exactly where the lecture's even-odd
//! (crossing-number) test says a point is inside, and bad polygons are refused.

use std::path::Path;

use crate::abi::HitKind;
use crate::cpu::traverse::{Ray, closest_hit};
use crate::{RenderOptions, prepare};
use glam::Vec3;

/// The crossing-number test in the z = 0 plane: a ray from `p` toward +x crosses the
/// boundary an odd number of times when `p` is inside. The oracle.
fn even_odd_inside(polygon: &[[f32; 2]], p: [f32; 2]) -> bool {
    let mut inside = false;
    for i in 0..polygon.len() {
        let (a, b) = (polygon[i], polygon[(i + 1) % polygon.len()]);
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
            if p[0] < x {
                inside = !inside;
            }
        }
    }
    inside
}

fn distance_to_boundary(polygon: &[[f32; 2]], p: [f32; 2]) -> f32 {
    (0..polygon.len())
        .map(|i| {
            let (a, b) = (polygon[i], polygon[(i + 1) % polygon.len()]);
            let (ax, ay, bx, by) = (a[0], a[1], b[0], b[1]);
            let (dx, dy) = (bx - ax, by - ay);
            let t = (((p[0] - ax) * dx + (p[1] - ay) * dy) / (dx * dx + dy * dy)).clamp(0.0, 1.0);
            ((ax + t * dx - p[0]).powi(2) + (ay + t * dy - p[1]).powi(2)).sqrt()
        })
        .fold(f32::INFINITY, f32::min)
}

fn scene_with(vertices: &str) -> Result<crate::Scene, String> {
    crate::scene::toml::parse(
        &format!("[[polygon]]\nvertices = {vertices}\n"),
        Path::new("polygon.toml"),
        Path::new("."),
    )
    .map_err(|e| e.to_string())
}

#[test]
fn triangulation_covers_exactly_the_even_odd_inside() {
    let shapes: [&[[f32; 2]]; 3] = [
        // An L, a five-pointed star (concave), and a comb with deep notches.
        &[
            [0.0, 0.0],
            [2.0, 0.0],
            [2.0, 1.0],
            [1.0, 1.0],
            [1.0, 2.0],
            [0.0, 2.0],
        ],
        &[
            [0.0, 1.0],
            [0.235, 0.324],
            [0.951, 0.309],
            [0.38, -0.124],
            [0.588, -0.809],
            [0.0, -0.4],
            [-0.588, -0.809],
            [-0.38, -0.124],
            [-0.951, 0.309],
            [-0.235, 0.324],
        ],
        &[
            [0.0, 0.0],
            [3.0, 0.0],
            [3.0, 2.0],
            [2.5, 2.0],
            [2.5, 0.5],
            [2.0, 0.5],
            [2.0, 2.0],
            [1.5, 2.0],
            [1.5, 0.5],
            [1.0, 0.5],
            [1.0, 2.0],
            [0.0, 2.0],
        ],
    ];
    let mut state = 12345u32;
    let mut random = move || {
        state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        (state >> 8) as f32 / 16_777_216.0
    };
    for shape in shapes {
        let text: Vec<String> = shape
            .iter()
            .map(|p| format!("[{}, {}, 0.0]", p[0], p[1]))
            .collect();
        let scene = scene_with(&format!("[{}]", text.join(", "))).unwrap();
        let prepared = prepare(&scene, &RenderOptions::default()).unwrap();
        let (mut inside_count, mut checked) = (0, 0);
        for _ in 0..4000 {
            let p = [random() * 4.0 - 1.0, random() * 4.0 - 1.5];
            if distance_to_boundary(shape, p) < 1e-4 {
                continue;
            }
            let ray = Ray {
                origin: Vec3::new(p[0], p[1], 1.0),
                direction: -Vec3::Z,
            };
            let hit = closest_hit(&prepared, &ray, f32::INFINITY).kind == HitKind::Triangle;
            let inside = even_odd_inside(shape, p);
            assert_eq!(hit, inside, "{shape:?} at {p:?}");
            inside_count += inside as usize;
            checked += 1;
        }
        assert!(inside_count > 100 && checked - inside_count > 100);
    }
}

#[test]
fn bad_polygons_are_refused() {
    for (vertices, expected) in [
        ("[[0, 0, 0], [1, 0, 0]]", "at least 3 vertices"),
        ("[[0, 0, 0], [1, 0, 0], [2, 0, 0]]", "no area"),
        (
            "[[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0.5]]",
            "not planar",
        ),
        (
            "[[0, 0, 0], [1, 1, 0], [1, 0, 0], [0, 1, 0]]",
            "intersects itself",
        ),
        ("[[0, 0, 0], [nan, 0, 0], [1, 1, 0]]", "not finite"),
    ] {
        let error = scene_with(vertices).unwrap_err();
        assert!(
            error.starts_with("polygon.toml: line 1: polygon 0: ") && error.contains(expected),
            "{vertices}: {error}"
        );
    }
}
