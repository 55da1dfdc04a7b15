//! A scene built in code, rendered on the GPU when there is one, else on the CPU:
//! `cargo run --example render_in_code` writes `in_code.png`.

use glam::Vec3;
use specula::scene::{Light, LightKind, Material, Plane, Scene, Sphere};
use specula::{RenderOptions, gpu, image_io, prepare};

fn main() -> anyhow::Result<()> {
    let mut scene = Scene::default();
    scene.camera.eye = Vec3::new(0.0, 1.5, 5.0);
    scene.camera.target = Vec3::new(0.0, 0.6, 0.0);
    scene.materials.push(Material {
        name: "mirror".into(),
        diffuse: Vec3::splat(0.1),
        specular: Vec3::ONE,
        shininess: 64.0,
        reflectivity: Vec3::splat(0.8),
        ..Material::default()
    });
    scene.spheres.push(Sphere {
        center: Vec3::new(0.0, 1.0, 0.0),
        radius: 1.0,
        material: 1,
    });
    scene.planes.push(Plane {
        normal: Vec3::Y,
        d: 0.0,
        material: 0,
    });
    scene.lights.push(Light {
        kind: LightKind::Directional {
            direction: Vec3::new(1.0, 2.0, 1.0).normalize(),
        },
        ..Light::default()
    });
    let prepared = prepare(&scene, &RenderOptions::default())?;
    let (image, stats) = match gpu::Renderer::new(&Default::default()) {
        Ok(mut renderer) => renderer.render(&prepared)?,
        Err(_) => specula::cpu::render(&prepared, &|_| {}),
    };
    image_io::write_png(std::path::Path::new("in_code.png"), &image, false)?;
    println!("rendered in {:.3} s", stats.seconds);
    Ok(())
}
