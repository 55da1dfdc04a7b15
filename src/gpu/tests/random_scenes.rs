//! Property test: random small scenes (spheres, planes, a few triangles, random lights of
//! every kind and random materials, mirrors and glass among them) render the same on the
//! GPU as on the CPU, within the bar of gpu_vs_cpu.rs: at most 0.1% of pixels over 2/255
//! and 0.01% over 8/255, with no validation message. Scenes come from a fixed seed, so a
//! failure names a case that can be rerun. Each case specialises new pipelines (its own
//! BVH depth and features), which dominates the time: two dozen cases.

use crate::compare::compare;
use crate::scene::{
    AreaShape, Light, LightKind, Material, Mesh, Plane, Projection, Scene, Sphere, Spot,
};
use crate::{RenderOptions, prepare};
use glam::Vec3;

/// A small deterministic generator (PCG-style LCG step with an xorshift output).
struct Random(u64);

impl Random {
    fn next(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 40) as f32) / (1u64 << 24) as f32
    }
    fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.next()
    }
    fn colour(&mut self) -> Vec3 {
        Vec3::new(self.next(), self.next(), self.next())
    }
    fn point(&mut self, r: f32) -> Vec3 {
        Vec3::new(self.range(-r, r), self.range(-r, r), self.range(-r, r))
    }
    fn below(&mut self, n: usize) -> usize {
        ((self.next() * n as f32) as usize).min(n - 1)
    }
}

fn random_scene(seed: u64) -> Scene {
    let mut r = Random(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1);
    let mut scene = Scene {
        width: 80,
        height: 60,
        ..Scene::default()
    };
    scene.camera.eye = Vec3::new(r.range(-1.0, 1.0), r.range(1.0, 3.0), 7.0);
    scene.camera.target = Vec3::new(0.0, 0.5, 0.0);
    if r.next() < 0.2 {
        scene.camera.projection = Projection::Orthographic { half_height: 3.0 };
    }
    scene.render.global_ambient = r.colour() * 0.3;
    scene.render.background = r.colour() * 0.2;
    scene.render.specular_model = if r.next() < 0.5 {
        crate::scene::SpecularModel::Phong
    } else {
        crate::scene::SpecularModel::Blinn
    };
    for _ in 0..4 {
        let kind = r.below(4);
        scene.materials.push(Material {
            ambient: r.colour() * 0.5,
            diffuse: r.colour(),
            specular: r.colour(),
            shininess: r.range(0.0, 100.0),
            emission: if r.next() < 0.2 {
                r.colour() * 0.3
            } else {
                Vec3::ZERO
            },
            reflectivity: if kind == 1 {
                r.colour() * 0.8
            } else {
                Vec3::ZERO
            },
            transparency: if kind == 2 {
                Vec3::splat(r.range(0.5, 0.95))
            } else {
                Vec3::ZERO
            },
            ior: r.range(1.1, 2.0),
            fresnel: r.next() < 0.5,
            ..Material::default()
        });
    }
    let material = |r: &mut Random| r.below(5) as u32;
    scene.planes.push(Plane {
        normal: Vec3::Y,
        d: 0.0,
        material: material(&mut r),
    });
    for _ in 0..1 + r.below(4) {
        let center = r.point(2.0) + Vec3::Y * 1.2;
        scene.spheres.push(Sphere {
            center,
            radius: r.range(0.3, 1.0),
            material: material(&mut r),
        });
    }
    let mut mesh = Mesh {
        material: material(&mut r),
        shading: Some(match r.below(3) {
            0 => crate::scene::ShadingMode::Flat,
            1 => crate::scene::ShadingMode::Gouraud,
            _ => crate::scene::ShadingMode::Phong,
        }),
        ..Mesh::default()
    };
    for t in 0..2 + r.below(5) as u32 {
        let base = r.point(2.0) + Vec3::Y;
        for _ in 0..3 {
            mesh.positions.push(base + r.point(0.8));
        }
        mesh.indices.push([3 * t, 3 * t + 1, 3 * t + 2]);
    }
    crate::scene::drop_degenerate_triangles(&mut mesh);
    mesh.normals = crate::scene::vertex_normals(&mesh.positions, &mesh.indices);
    scene.meshes.push(mesh);
    for _ in 0..1 + r.below(3) {
        let colour = r.colour();
        let kind = match r.below(4) {
            0 => LightKind::Directional {
                direction: (r.point(1.0) + Vec3::Y * 1.5).normalize(),
            },
            1 => LightKind::Positional {
                position: r.point(3.0) + Vec3::Y * 4.0,
                spot: Spot {
                    direction: Vec3::NEG_Y,
                    cutoff_deg: if r.next() < 0.5 {
                        180.0
                    } else {
                        r.range(10.0, 80.0)
                    },
                    exponent: r.range(0.0, 20.0),
                },
                constant_attenuation: 1.0,
                linear_attenuation: r.range(0.0, 0.2),
                quadratic_attenuation: r.range(0.0, 0.05),
            },
            2 => LightKind::GltfPoint {
                position: r.point(3.0) + Vec3::Y * 4.0,
                range: Some(r.range(5.0, 20.0)),
            },
            _ => LightKind::Area {
                shape: AreaShape::Rect {
                    corner: r.point(2.0) + Vec3::Y * 4.0,
                    edge_u: Vec3::X * r.range(0.5, 2.0),
                    edge_v: Vec3::Z * r.range(0.5, 2.0),
                },
                samples: 4,
                constant_attenuation: 1.0,
                linear_attenuation: 0.0,
                quadratic_attenuation: 0.02,
            },
        };
        scene.lights.push(Light {
            kind,
            ambient: colour * 0.1,
            diffuse: colour * 10.0f32.min(1.0 / colour.max_element().max(0.1)),
            specular: colour,
        });
    }
    scene
}

#[test]
fn random_scenes_agree_between_backends() {
    let Some(mut renderer) =
        crate::test_support::validated_gpu_renderer("the random-scene GPU test")
    else {
        return;
    };
    for case in 0..24 {
        let scene = random_scene(case);
        scene
            .validate(std::path::Path::new("random"))
            .unwrap_or_else(|e| panic!("case {case}: {e}"));
        let prepared = prepare(&scene, &RenderOptions::default()).unwrap();
        let (cpu, _) = crate::cpu::render(&prepared, &|_| {});
        let (gpu, _) = renderer.render(&prepared).unwrap();
        let c = compare(&gpu, &cpu, false, &[2, 8]);
        assert!(
            c.fraction_over(2) <= 0.001 && c.fraction_over(8) <= 0.0001,
            "case {case}: {:.3}% over 2/255, {:.3}% over 8/255, max {}",
            100.0 * c.fraction_over(2),
            100.0 * c.fraction_over(8),
            c.max_difference
        );
        crate::test_support::assert_no_validation_messages(&format!("case {case}"));
    }
}
