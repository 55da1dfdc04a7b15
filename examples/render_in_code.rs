//! A scene built in code, rendered on the GPU when there is one, else on the CPU:
//! `cargo run --example render_in_code` writes `in_code.png`.

use glam::Vec3;
use specula::scene::{Light, LightKind, Material, Plane, Scene, Sphere};

fn main() -> Result<(), specula::Error> {
    let mut scene = Scene::default();
    scene.camera.eye = Vec3::new(0.0, 1.5, 5.0);
    scene.camera.target = Vec3::new(0.0, 0.6, 0.0);
    let mirror = Material {
        name: "mirror".into(),
        reflectivity: Vec3::splat(0.8),
        ..Material::default()
    };
    scene.materials.push(mirror);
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
    let direction = Vec3::new(1.0, 2.0, 1.0).normalize();
    scene.lights.push(Light {
        kind: LightKind::Directional { direction },
        ..Light::default()
    });
    let (image, stats) = specula::render(&scene, &Default::default(), specula::Backend::Auto)?;
    specula::image_io::write_png(std::path::Path::new("in_code.png"), &image, false)?;
    println!("rendered in {:.3} s", stats.seconds);
    Ok(())
}
