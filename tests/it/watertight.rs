//! The ray/triangle test is watertight on both backends: a ray aimed at a vertex or an
//! edge that triangles share hits one of them. Oracle: the surface is a continuous,
//! jittered and tilted grid, so every ray aimed inside it must hit it, and nothing else
//! is in the scene.

use glam::{Mat3, Vec3};
use specula::scene::{Mesh, Scene};
use specula::{Backend, Engine, GpuRay, GpuRayHit, HitKind, Query, RenderOptions};

/// Cells of the grid along each side.
const CELLS: usize = 48;

/// A small deterministic generator (64-bit LCG, high bits).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
}

/// The grid's vertices, jittered within their cells and rotated off the axes so that
/// their coordinates round, and its two triangles a cell.
fn grid(random: &mut Lcg) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let rotation = Mat3::from_euler(glam::EulerRot::XYZ, 0.4, 0.7, 0.2);
    let n = CELLS + 1;
    let mut positions = Vec::with_capacity(n * n);
    for j in 0..n {
        for i in 0..n {
            let jitter = |r: &mut Lcg| {
                if i == 0 || j == 0 || i == CELLS || j == CELLS {
                    0.0
                } else {
                    (r.next() - 0.5) * 0.6
                }
            };
            let x = i as f32 + jitter(random);
            let y = j as f32 + jitter(random);
            positions.push(
                rotation * Vec3::new(x * 0.1 - 2.4, y * 0.1 - 2.4, 0.0) + Vec3::new(0.3, -0.2, 0.1),
            );
        }
    }
    let mut indices = Vec::new();
    for j in 0..CELLS {
        for i in 0..CELLS {
            let v = |i: usize, j: usize| (j * n + i) as u32;
            indices.push([v(i, j), v(i + 1, j), v(i + 1, j + 1)]);
            indices.push([v(i, j), v(i + 1, j + 1), v(i, j + 1)]);
        }
    }
    (positions, indices)
}

#[test]
fn rays_through_shared_vertices_and_edges_hit_on_both_backends() {
    let mut random = Lcg(0x5eed);
    let (positions, indices) = grid(&mut random);
    let n = CELLS + 1;
    // Aim at every interior vertex and at the midpoint of every interior edge's
    // endpoints, from origins scattered on both sides of the grid.
    let mut targets = Vec::new();
    for j in 1..CELLS {
        for i in 1..CELLS {
            let p = positions[j * n + i];
            targets.push(p);
            for (di, dj) in [(1, 0), (0, 1), (1, 1)] {
                targets.push(0.5 * (p + positions[(j + dj) * n + i + di]));
            }
        }
    }
    let mut rays = Vec::new();
    for target in &targets {
        for _ in 0..4 {
            let origin = Vec3::new(
                random.next() * 8.0 - 4.0,
                random.next() * 8.0 - 4.0,
                random.next() * 8.0 - 4.0,
            );
            let direction = (*target - origin).normalize();
            rays.push(GpuRay {
                origin: origin.into(),
                t_max: f32::MAX,
                direction: direction.into(),
                _pad: 0,
            });
        }
    }
    let mut scene = Scene::default();
    scene.meshes.push(Mesh {
        name: "grid".into(),
        normals: specula::scene::vertex_normals(&positions, &indices),
        positions,
        indices,
        material: 0,
        ..Mesh::default()
    });
    for backend in [Backend::Cpu, Backend::Gpu] {
        let mut engine = match Engine::new(backend, &Default::default()) {
            Ok(engine) => engine,
            Err(e) => {
                assert!(
                    std::env::var_os("CI").is_none(),
                    "CI needs a Vulkan device: {e}"
                );
                eprintln!(
                    "\n*** SKIPPED: no Vulkan device, the GPU's watertightness not checked: {e} ***\n"
                );
                continue;
            }
        };
        let prepared = engine
            .prepare(&scene, &RenderOptions::default())
            .expect("prepare");
        for query in [Query::Closest, Query::Any] {
            let mut hits = vec![GpuRayHit::default(); rays.len()];
            engine
                .trace_into(&prepared, &rays, query, &mut hits)
                .expect("trace");
            let expected = match query {
                Query::Closest => HitKind::Triangle.code(),
                Query::Any => 1,
            };
            let missed: Vec<usize> = (0..rays.len())
                .filter(|&i| hits[i].kind != expected)
                .collect();
            assert!(
                missed.is_empty(),
                "{backend:?} {query:?}: {} of {} rays aimed at shared vertices and edges missed (first: {:?})",
                missed.len(),
                rays.len(),
                missed.first().map(|&i| rays[i])
            );
        }
    }
}
