//! A scene built in code is either rendered or refused with an error naming what is
//! wrong, never a panic: every index out of range, every kind of non-finite number, and
//! arrays empty or of the wrong length, each alone in an otherwise good scene.

use glam::{Vec2, Vec3};
use specula::scene::{
    AreaShape, Filter, Light, LightKind, Material, MaterialMaps, Mesh, Plane, Scene, Sphere,
    TexelEncoding, Texture, TextureRef, Wrap,
};
use specula::{Backend, RenderOptions};

/// A small scene that renders: a textured triangle, a sphere and a plane under a light.
fn good_scene() -> Scene {
    let mut scene = Scene {
        width: 8,
        height: 8,
        ..Scene::default()
    };
    scene.camera.eye = Vec3::new(0.0, 0.5, 4.0);
    scene.textures.push(Texture {
        name: "checker".into(),
        width: 2,
        height: 2,
        texels: vec![u32::MAX, 0xff00_0000, 0xff00_0000, u32::MAX].into(),
        encoding: TexelEncoding::Srgb8,
        wrap_s: Wrap::Repeat,
        wrap_t: Wrap::Repeat,
        filter: Filter::Linear,
    });
    scene.materials.push(Material {
        name: "textured".into(),
        maps: MaterialMaps {
            base_color: Some(TextureRef::new(0)),
            ..MaterialMaps::NONE
        },
        ..Material::default()
    });
    scene.meshes.push(Mesh {
        name: "triangle".into(),
        positions: vec![Vec3::new(-1.0, 0.0, 0.0), Vec3::X, Vec3::Y],
        normals: vec![Vec3::Z; 3],
        uvs: vec![Vec2::ZERO, Vec2::X, Vec2::Y],
        indices: vec![[0, 1, 2]],
        material: 1,
        ..Mesh::default()
    });
    scene.spheres.push(Sphere {
        center: Vec3::new(1.5, 0.5, 0.0),
        radius: 0.5,
        material: 0,
    });
    scene.planes.push(Plane {
        normal: Vec3::Y,
        d: 1.0,
        material: 0,
    });
    scene.lights.push(Light::default());
    scene
}

fn render(scene: &Scene) -> Result<specula::Image, String> {
    let options = RenderOptions::default();
    specula::render(scene, &options, Backend::Cpu)
        .map(|(image, _)| image)
        .map_err(|e| e.to_string())
}

/// A change to the good scene: what it spoils, the change, and the words its refusal must
/// contain.
type BadScene = (&'static str, Box<dyn Fn(&mut Scene)>, &'static str);

fn bad_scenes() -> Vec<BadScene> {
    vec![
        (
            "sphere material",
            Box::new(|s| s.spheres[0].material = 7),
            "sphere 0: material index 7",
        ),
        (
            "plane material",
            Box::new(|s| s.planes[0].material = 7),
            "plane 0: material index 7",
        ),
        (
            "mesh material",
            Box::new(|s| s.meshes[0].material = 7),
            "material index 7",
        ),
        (
            "vertex index",
            Box::new(|s| s.meshes[0].indices[0][2] = 3),
            "out of range for 3 vertices",
        ),
        (
            "texture index",
            Box::new(|s| s.materials[1].maps.base_color = Some(TextureRef::new(1))),
            "texture index",
        ),
        (
            "normals",
            Box::new(|s| s.meshes[0].normals.pop().map(drop).unwrap_or(())),
            "2 normals for 3",
        ),
        (
            "uvs",
            Box::new(|s| s.meshes[0].uvs.push(Vec2::ZERO)),
            "4 uvs for 3",
        ),
        (
            "texels",
            Box::new(|s| s.textures[0].texels = s.textures[0].texels[..3].into()),
            "3 texels for 2x2",
        ),
        (
            "texture size",
            Box::new(|s| s.textures[0].width = 0),
            "texels for 0x2",
        ),
        (
            "empty materials",
            Box::new(|s| s.materials.clear()),
            "material index",
        ),
        (
            "NaN position",
            Box::new(|s| s.meshes[0].positions[1].x = f32::NAN),
            "position 1 is not finite",
        ),
        (
            "NaN normal",
            Box::new(|s| s.meshes[0].normals[1].y = f32::NAN),
            "normal 1 is not finite",
        ),
        (
            "NaN uv",
            Box::new(|s| s.meshes[0].uvs[2].x = f32::NAN),
            "uv 2 is not finite",
        ),
        (
            "alpha",
            Box::new(|s| s.materials[1].maps.alpha = 1.5),
            "alpha 1.5 must be between 0 and 1",
        ),
        (
            "tangents",
            Box::new(|s| s.meshes[0].tangents = vec![glam::Vec4::X]),
            "1 tangents for 3 positions",
        ),
        (
            "near plane",
            Box::new(|s| s.camera.near = -1.0),
            "near -1 and far inf",
        ),
        (
            "NaN sphere",
            Box::new(|s| s.spheres[0].radius = f32::NAN),
            "sphere 0: non-finite",
        ),
        (
            "infinite plane d",
            Box::new(|s| s.planes[0].d = f32::INFINITY),
            "plane 0: non-finite",
        ),
        (
            "NaN diffuse",
            Box::new(|s| s.materials[0].diffuse.y = f32::NAN),
            "non-finite",
        ),
        (
            "NaN eye",
            Box::new(|s| s.camera.eye.z = f32::NAN),
            "camera: non-finite",
        ),
        (
            "eye at target",
            Box::new(|s| s.camera.target = s.camera.eye),
            "eye and target",
        ),
        (
            "NaN ambient",
            Box::new(|s| s.render.global_ambient.x = f32::NAN),
            "non-finite colour",
        ),
        (
            "NaN light",
            Box::new(|s| s.lights[0].diffuse.x = f32::NAN),
            "light 0: non-finite",
        ),
        (
            "zero light direction",
            Box::new(|s| {
                s.lights[0].kind = LightKind::Directional {
                    direction: Vec3::ZERO,
                }
            }),
            "light 0: direction",
        ),
        (
            "no light samples",
            Box::new(|s| {
                s.lights[0].kind = LightKind::Area {
                    shape: AreaShape::Sphere {
                        center: Vec3::Y,
                        radius: 0.1,
                    },
                    samples: 0,
                    constant_attenuation: 1.0,
                    linear_attenuation: 0.0,
                    quadratic_attenuation: 0.0,
                }
            }),
            "samples 0",
        ),
        ("zero width", Box::new(|s| s.width = 0), "image size 0x8"),
        (
            "max depth",
            Box::new(|s| s.render.max_depth = 1000),
            "max_depth 1000",
        ),
    ]
}

#[test]
fn the_good_scene_renders() {
    let image = render(&good_scene()).expect("the good scene renders");
    assert!(image.pixels.iter().any(|p| p.max_element() > 0.0));
}

#[test]
fn every_bad_scene_is_refused_with_what_is_wrong() {
    for (what, spoil, expected) in bad_scenes() {
        let mut scene = good_scene();
        spoil(&mut scene);
        let result = std::panic::catch_unwind(|| render(&scene));
        match result {
            Err(_) => panic!("{what}: the render panicked"),
            Ok(Ok(_)) => panic!("{what}: rendered, but should have been refused"),
            Ok(Err(message)) => assert!(
                message.contains(expected),
                "{what}: {message:?} does not say {expected:?}"
            ),
        }
    }
}

#[test]
fn empty_arrays_render_the_background() {
    let mut scene = Scene {
        width: 4,
        height: 3,
        ..Scene::default()
    };
    scene.materials.clear();
    scene.render.background = Vec3::new(0.25, 0.5, 0.75);
    let image = render(&scene).expect("an empty scene renders");
    assert!(image.pixels.iter().all(|&p| p == scene.render.background));
}
