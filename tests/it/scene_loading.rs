//! The loaders against what the files say: triangle counts, cameras and lights read off
//! the sample files' JSON (see `tests/data/README.md`), and the TOML format's OpenGL
//! defaults written out by hand.
//!
//! Each sample is also rendered small on the CPU, with a sanity oracle: a render that
//! works shows the model, so at least 3% of the pixels differ from the background, and
//! the image has at least as many distinct 8-bit colours as the model has shades: 2 for
//! the Cameras square (one flat face under a headlight, and the background), 3 for the
//! Box (two faces in view), 16 for the curved or lit-by-several-lights models.

use std::collections::HashSet;
use std::path::Path;

use crate::common::{load_scene, toml_scene};
use glam::Vec3;
use specula::RenderOptions;
use specula::scene::{
    Camera, Light, LightKind, Material, MaterialMaps, Projection, RenderSettings, Scene,
    ShadingMode, SpecularModel, Spot,
};

fn assert_vec_close(what: &str, actual: Vec3, expected: Vec3, tolerance: f32) {
    assert!(
        (actual - expected).abs().max_element() <= tolerance,
        "{what}: got {actual:?}, expected {expected:?}"
    );
}

/// Renders `scene` at 64×48 and checks that the image shows something, in at least
/// `min_colours` distinct colours (background included).
fn assert_renders_something(name: &str, scene: &Scene, min_colours: usize) {
    let prepared = specula::prepare(
        scene,
        &RenderOptions {
            width: Some(64),
            height: Some(48),
            ..RenderOptions::default()
        },
    )
    .unwrap_or_else(|e| panic!("{name}: {e}"));
    let (image, _) = crate::common::cpu_render(&prepared, &|_| {});
    assert_eq!((image.width, image.height), (64, 48));
    let rgb = image.to_rgb8(scene.render.srgb);
    let background = image_background(scene);
    let pixels: Vec<[u8; 3]> = rgb.chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect();
    let not_background = pixels.iter().filter(|&&p| p != background).count();
    let distinct: HashSet<[u8; 3]> = pixels.iter().copied().collect();
    assert!(
        not_background * 100 >= pixels.len() * 3 && distinct.len() >= min_colours,
        "{name}: {not_background} of {} pixels differ from the background, {} distinct colours, \
         at least {min_colours} expected",
        pixels.len(),
        distinct.len()
    );
}

fn image_background(scene: &Scene) -> [u8; 3] {
    scene
        .render
        .background
        .to_array()
        .map(|c| specula::image_io::quantize(c, scene.render.srgb))
}

// ---------------------------------------------------------------------------------------
// glTF samples.

#[test]
fn box_has_12_triangles_a_framing_camera_and_a_headlight() {
    let scene = load_scene("tests/data/Box/Box.gltf");
    assert_eq!(scene.triangle_count(), 12);
    assert!(scene.warnings.is_empty(), "{:?}", scene.warnings);
    // The node's matrix rotates the ±0.5 cube onto itself.
    let bounds = scene.bounds();
    assert_vec_close("bounds min", bounds.min, Vec3::splat(-0.5), 1e-5);
    assert_vec_close("bounds max", bounds.max, Vec3::splat(0.5), 1e-5);

    // No camera in the file: a perspective camera aimed at the centre with every corner of
    // the bounds inside its vertical field of view.
    let camera = scene.camera;
    let Projection::Perspective { fov_y_deg } = camera.projection else {
        panic!("{:?}", camera.projection)
    };
    assert_vec_close("target", camera.target, Vec3::ZERO, 1e-5);
    let forward = (camera.target - camera.eye).normalize();
    for i in 0..8 {
        let corner = Vec3::new(
            if i & 1 == 0 { -0.5 } else { 0.5 },
            if i & 2 == 0 { -0.5 } else { 0.5 },
            if i & 4 == 0 { -0.5 } else { 0.5 },
        );
        let angle = forward.angle_between(corner - camera.eye).to_degrees();
        assert!(
            angle < 0.5 * fov_y_deg,
            "corner {corner} is {angle}° off axis"
        );
    }

    // No lights: one white, unattenuated point light at the eye.
    assert_eq!(
        scene.lights,
        vec![Light {
            kind: LightKind::Positional {
                position: camera.eye,
                spot: Spot {
                    direction: (camera.target - camera.eye).normalize(),
                    cutoff_deg: 180.0,
                    exponent: 0.0,
                },
                constant_attenuation: 1.0,
                linear_attenuation: 0.0,
                quadratic_attenuation: 0.0,
            },
            ambient: Vec3::ZERO,
            diffuse: Vec3::ONE,
            specular: Vec3::ONE,
        }]
    );
    assert!(scene.render.srgb);
    assert_renders_something("Box", &scene, 3);
}

#[test]
fn cameras_has_a_perspective_and_an_orthographic_camera() {
    let path = Path::new("tests/data/Cameras/Cameras.gltf");
    let scene = load_scene("tests/data/Cameras/Cameras.gltf");
    assert_eq!(scene.triangle_count(), 2);
    // Camera 0: yfov 0.7 rad, aspect ratio 1, at node translation (0.5, 0.5, 3) looking
    // down −z.
    assert_eq!(
        scene.camera.projection,
        Projection::Perspective {
            fov_y_deg: 0.7f32.to_degrees()
        }
    );
    assert_vec_close("eye", scene.camera.eye, Vec3::new(0.5, 0.5, 3.0), 1e-6);
    assert_vec_close(
        "forward",
        (scene.camera.target - scene.camera.eye).normalize(),
        -Vec3::Z,
        1e-6,
    );
    assert_eq!((scene.width, scene.height), (600, 600));

    let orthographic = specula::Scene::load_with(path, &camera(1)).expect("--camera 1");
    assert_eq!(
        orthographic.camera.projection,
        Projection::Orthographic { half_height: 1.0 }
    );
    assert_vec_close(
        "eye",
        orthographic.camera.eye,
        Vec3::new(0.5, 0.5, 3.0),
        1e-6,
    );
    assert_eq!((orthographic.width, orthographic.height), (600, 600));
    let explicit_first = specula::Scene::load_with(path, &camera(0)).expect("--camera 0");
    assert_eq!(explicit_first.camera, scene.camera);

    let error = specula::Scene::load_with(path, &camera(2)).expect_err("--camera 2");
    assert!(error.to_string().contains("2 camera(s)"), "{error}");

    assert_renders_something("Cameras", &scene, 2);
    assert_renders_something("Cameras, orthographic", &orthographic, 2);
}

#[test]
fn duck_has_4212_triangles_and_its_camera() {
    let scene = load_scene("tests/data/Duck/Duck.gltf");
    assert_eq!(scene.triangle_count(), 4212);
    // The camera node's matrix under the root's 0.01 scale: eye = 0.01 × translation,
    // forward = −(third column), up = second column; yfov 0.6606 rad, aspect 1.5.
    let camera = scene.camera;
    assert_vec_close(
        "eye",
        camera.eye,
        Vec3::new(4.001_13, 4.632_64, -4.310_78),
        1e-4,
    );
    assert_vec_close(
        "forward",
        (camera.target - camera.eye).normalize(),
        -Vec3::new(0.536_475, 0.621_148, -0.571_288),
        1e-5,
    );
    assert_vec_close(
        "up",
        camera.up.normalize(),
        Vec3::new(-0.425_205, 0.783_693, 0.452_797),
        1e-5,
    );
    let Projection::Perspective { fov_y_deg } = camera.projection else {
        panic!("{:?}", camera.projection)
    };
    assert!((fov_y_deg - 37.849_17).abs() < 1e-3, "{fov_y_deg}");
    assert_eq!((scene.width, scene.height), (900, 600));
    // The texture is present and loads without a warning.
    assert!(scene.warnings.is_empty(), "{:?}", scene.warnings);
    assert_eq!(scene.textures.len(), 1);
    assert_renders_something("Duck", &scene, 16);
}

#[test]
fn lights_point_has_three_gltf_point_lights_with_range() {
    let scene = load_scene("tests/data/Lights/LightsPoint.gltf");
    assert_eq!(scene.triangle_count(), 2);
    let expected = [
        (Vec3::new(2.0, 1.0, 0.0), Vec3::new(360.0, 0.0, 0.0)),
        (
            Vec3::new(-1.0, 1.0, -1.732_050_8),
            Vec3::new(0.0, 360.0, 0.0),
        ),
        (
            Vec3::new(-1.0, 1.0, 1.732_050_8),
            Vec3::new(0.0, 0.0, 360.0),
        ),
    ];
    assert_eq!(scene.lights.len(), 3);
    // In document order: red, green, blue.
    for (light, (expected_position, colour)) in scene.lights.iter().zip(expected) {
        let LightKind::GltfPoint { position, range } = light.kind else {
            panic!("{:?}", light.kind)
        };
        assert_vec_close("position", position, expected_position, 1e-5);
        assert_eq!(range, Some(10.0));
        // colour × intensity in diffuse and specular, no ambient.
        assert_eq!((light.diffuse, light.specular), (colour, colour));
        assert_eq!(light.ambient, Vec3::ZERO);
    }
    assert_renders_something("LightsPoint", &scene, 16);
}

#[test]
fn lights_spot_has_three_gltf_spot_lights() {
    let scene = load_scene("tests/data/Lights/LightsSpot.gltf");
    assert_eq!(scene.triangle_count(), 2);
    let expected = [
        (Vec3::new(2.0, 5.0, 0.0), Vec3::new(360.0, 0.0, 0.0), None),
        (
            Vec3::new(-1.0, 5.0, -1.732_050_8),
            Vec3::new(0.0, 360.0, 0.0),
            None,
        ),
        (
            Vec3::new(-1.0, 5.0, 1.732_050_8),
            Vec3::new(0.0, 0.0, 360.0),
            Some(40.0),
        ),
    ];
    assert_eq!(scene.lights.len(), 3);
    for (light, (expected_position, colour, expected_range)) in scene.lights.iter().zip(expected) {
        let LightKind::GltfSpot {
            position,
            direction,
            inner_cone_angle,
            outer_cone_angle,
            range,
        } = light.kind
        else {
            panic!("{:?}", light.kind)
        };
        assert_eq!((light.diffuse, light.specular), (colour, colour));
        assert_vec_close("position", position, expected_position, 1e-5);
        // Every node's rotation turns −z to point straight down.
        assert_vec_close("direction", direction, -Vec3::Y, 1e-5);
        // innerConeAngle 0.31415927 and outerConeAngle 0.52359879 (π/10 and π/6).
        assert!((inner_cone_angle - std::f32::consts::PI / 10.0).abs() < 1e-6);
        assert!((outer_cone_angle - std::f32::consts::FRAC_PI_6).abs() < 1e-6);
        assert_eq!(range, expected_range);
    }
    assert_renders_something("LightsSpot", &scene, 16);
}

#[test]
fn flight_helmet_warns_about_missing_images_and_loads() {
    let scene = load_scene("tests/data/FlightHelmet/FlightHelmet.gltf");
    assert_eq!(scene.triangle_count(), 94_722);
    assert!(
        scene
            .warnings
            .iter()
            .any(|w| w.contains("missing") && w.contains("FlightHelmet")),
        "{:?}",
        scene.warnings
    );
    assert_renders_something("FlightHelmet", &scene, 16);
}

#[test]
fn metal_rough_spheres_has_a_million_instanced_triangles() {
    let scene =
        load_scene("tests/data/MetalRoughSpheresNoTextures/MetalRoughSpheresNoTextures.gltf");
    // 1,040,409 triangles in the index accessors; 98 of the meshes have 2 triangles of
    // exactly zero area each (computed from the .bin in f64), which the loader drops.
    assert_eq!(scene.triangle_count(), 1_040_409 - 98 * 2);
    assert_renders_something("MetalRoughSpheresNoTextures", &scene, 16);
}

// ---------------------------------------------------------------------------------------
// The default scene.

#[test]
fn default_scene_has_every_kind_of_object_and_light() {
    let scene = specula::scene::builtin::default_scene().expect("default scene");
    let shadings: Vec<_> = scene.meshes.iter().map(|m| m.shading).collect();
    assert_eq!(
        shadings,
        vec![
            Some(ShadingMode::Flat),
            Some(ShadingMode::Gouraud),
            Some(ShadingMode::Phong)
        ]
    );
    // The gold sphere, a mirror and a glass sphere.
    assert_eq!(scene.spheres.len(), 3);
    let material = |i: usize| &scene.materials[scene.spheres[i].material as usize];
    assert!(material(1).reflectivity.min_element() > 0.5);
    assert!(material(2).transparency.min_element() > 0.5 && material(2).fresnel);
    assert_eq!(scene.planes.len(), 1);
    assert_eq!(scene.lights.len(), 3);
    let mut kinds = Vec::new();
    for light in &scene.lights {
        kinds.push(match light.kind {
            LightKind::Positional { spot, .. } if spot.cutoff_deg == 180.0 => "point",
            LightKind::Positional { spot, .. } if spot.cutoff_deg < 180.0 => "spot",
            LightKind::Directional { .. } => "directional",
            other => panic!("{other:?}"),
        });
    }
    assert_eq!(kinds, ["point", "spot", "directional"]);
    assert!(scene.warnings.is_empty());
    assert_renders_something("default scene", &scene, 16);
}

// ---------------------------------------------------------------------------------------
// The TOML format's defaults and conversions.

#[test]
fn toml_defaults_are_opengl_defaults() {
    let scene = toml_scene(
        r#"
[camera]

[[material]]
name = "m"

[[light]]

[[light]]
position = [1.0, 2.0, 3.0, 1.0]
"#,
    );
    assert_eq!(
        scene.camera,
        Camera {
            eye: Vec3::new(0.0, 0.0, 5.0),
            target: Vec3::ZERO,
            up: Vec3::new(0.0, 1.0, 0.0),
            projection: Projection::Perspective { fov_y_deg: 45.0 },
            ..Camera::default()
        }
    );
    assert_eq!((scene.width, scene.height), (800, 600));
    assert_eq!(
        scene.render,
        RenderSettings {
            shading: ShadingMode::Phong,
            specular_model: SpecularModel::Phong,
            global_ambient: Vec3::splat(0.2),
            background: Vec3::ZERO,
            shadows: true,
            srgb: false,
            max_depth: 5,
            // Not OpenGL's defaults: docs/lighting-model.md says why.
            local_viewer: true,
            two_side: true,
            environment: None,
        }
    );
    // GL_AMBIENT (0.2), GL_DIFFUSE (0.8), GL_SPECULAR (0), GL_SHININESS (0), GL_EMISSION (0);
    // material 0 is the same default for objects that name none.
    let gl_material = |name: &str| Material {
        name: name.into(),
        ambient: Vec3::splat(0.2),
        diffuse: Vec3::splat(0.8),
        specular: Vec3::ZERO,
        shininess: 0.0,
        emission: Vec3::ZERO,
        // Whitted's terms default to an opaque, non-reflective material of ior 1.5.
        reflectivity: Vec3::ZERO,
        transparency: Vec3::ZERO,
        ior: 1.5,
        fresnel: false,
        maps: MaterialMaps::NONE,
    };
    assert_eq!(
        scene.materials,
        vec![gl_material("default"), gl_material("m")]
    );
    // GL_LIGHT0: GL_POSITION (0, 0, 1, 0), ambient 0, diffuse and specular 1.
    assert_eq!(
        scene.lights[0],
        Light {
            kind: LightKind::Directional {
                direction: Vec3::new(0.0, 0.0, 1.0)
            },
            ambient: Vec3::ZERO,
            diffuse: Vec3::ONE,
            specular: Vec3::ONE,
        }
    );
    // A positional light: GL_SPOT_DIRECTION (0, 0, −1), GL_SPOT_CUTOFF 180,
    // GL_SPOT_EXPONENT 0, attenuation (1, 0, 0).
    assert_eq!(
        scene.lights[1].kind,
        LightKind::Positional {
            position: Vec3::new(1.0, 2.0, 3.0),
            spot: Spot {
                direction: Vec3::new(0.0, 0.0, -1.0),
                cutoff_deg: 180.0,
                exponent: 0.0,
            },
            constant_attenuation: 1.0,
            linear_attenuation: 0.0,
            quadratic_attenuation: 0.0,
        }
    );
}

#[test]
fn toml_without_a_camera_frames_the_scene() {
    let scene = toml_scene(
        r#"
[[sphere]]
center = [10.0, 0.0, 0.0]
radius = 2.0
"#,
    );
    assert_vec_close(
        "target",
        scene.camera.target,
        Vec3::new(10.0, 0.0, 0.0),
        1e-5,
    );
    let distance = scene.camera.eye.distance(scene.camera.target);
    assert!(distance > 2.0 / (22.5f32).to_radians().sin(), "{distance}");
}

#[test]
fn toml_conversions() {
    let scene = toml_scene(
        r#"
[camera]
up = [0.0, 0.0, 1.0]
eye = [5.0, 0.0, 0.0]
width = 320
height = 200

[[material]]
name = "rgba"
diffuse = [0.1, 0.2, 0.3, 0.5]
emission = [0.4, 0.5, 0.6, 1.0]

[[light]]
position = [2.0, 4.0, 6.0, 2.0]

[[light]]
position = [0.0, 3.0, 4.0, 0.0]
spot_direction = [0.0, 0.0, -2.0]

[[light]]
position = [1.0, 1.0, 1.0, -0.5]
spot_direction = [0.0, -3.0, 0.0]
spot_cutoff = 45.0

[[plane]]
normal = [0.0, 2.0, 0.0]
d = 4.0
material = "rgba"
"#,
    );
    assert_eq!(scene.camera.up, Vec3::Z);
    assert_eq!((scene.width, scene.height), (320, 200));
    // Alpha is ignored.
    assert_eq!(scene.materials[1].diffuse, Vec3::new(0.1, 0.2, 0.3));
    assert_eq!(scene.materials[1].emission, Vec3::new(0.4, 0.5, 0.6));
    // w ≠ 0: the position is (x, y, z) / w.
    let LightKind::Positional { position, .. } = scene.lights[0].kind else {
        panic!("{:?}", scene.lights[0].kind)
    };
    assert_eq!(position, Vec3::new(1.0, 2.0, 3.0));
    // w = 0: a unit direction toward the light.
    assert_eq!(
        scene.lights[1].kind,
        LightKind::Directional {
            direction: Vec3::new(0.0, 0.6, 0.8)
        }
    );
    // A negative w divides too; the spot axis is normalised.
    let LightKind::Positional { position, spot, .. } = scene.lights[2].kind else {
        panic!("{:?}", scene.lights[2].kind)
    };
    assert_eq!(position, Vec3::new(-2.0, -2.0, -2.0));
    assert_eq!(spot.direction, Vec3::new(0.0, -1.0, 0.0));
    assert_eq!(spot.cutoff_deg, 45.0);
    // The plane 2y + 4 = 0 is y + 2 = 0: normal normalised, d scaled with it.
    assert_eq!(scene.planes[0].normal, Vec3::Y);
    assert_eq!(scene.planes[0].d, 2.0);
    assert_eq!(scene.planes[0].material, 1);
}

#[test]
fn toml_mesh_file_loads_gltf_with_its_transform() {
    let scene = toml_scene(
        r#"
[[mesh]]
file = "Box/Box.gltf"
translate = [1.0, 2.0, 3.0]
scale = 2.0
shading = "flat"
"#,
    );
    assert_eq!(scene.triangle_count(), 12);
    assert_eq!(scene.meshes[0].shading, Some(ShadingMode::Flat));
    let bounds = scene.bounds();
    assert_vec_close("min", bounds.min, Vec3::new(0.0, 1.0, 2.0), 1e-5);
    assert_vec_close("max", bounds.max, Vec3::new(2.0, 3.0, 4.0), 1e-5);
    // The Box's material follows the default one.
    assert_eq!(scene.materials.len(), 2);
    assert_eq!(scene.meshes[0].material, 1);
}

/// `specula info` reports the device bytes a triangle takes: 80-byte wide nodes and
/// 48-byte triangles, counted from the prepared scene.
#[test]
fn info_reports_the_bytes_a_triangle_takes() {
    let path = "tests/data/FlightHelmet/FlightHelmet.gltf";
    let out = crate::common::specula_command()
        .args(["info", path])
        .output()
        .unwrap();
    assert!(out.status.success());
    let stdout = String::from_utf8_lossy(&out.stdout);
    let line = stdout
        .lines()
        .find(|l| l.starts_with("device:"))
        .unwrap_or_else(|| panic!("no device line in {stdout}"));
    let prepared = specula::prepare(&load_scene(path), &RenderOptions::default()).unwrap();
    let trees = prepared.trees();
    let expected = (80 * trees.wide_nodes as u64 + trees.wide_triangle_bytes) as f64
        / prepared.triangle_count() as f64;
    assert!(
        line.contains(&format!("({expected:.0} B a triangle)")),
        "expected {expected:.0} B a triangle: {line}"
    );
}

#[test]
fn a_scene_prepared_for_the_gpu_alone_renders_the_same_on_the_cpu() {
    let scene = Scene::load(Path::new("tests/data/Duck/Duck.gltf")).expect("load");
    let full = specula::prepare(
        &scene,
        &RenderOptions {
            width: Some(96),
            height: Some(64),
            ..RenderOptions::default()
        },
    )
    .expect("prepare");
    let gpu_only = specula::prepare(
        &scene,
        &RenderOptions {
            width: Some(96),
            height: Some(64),
            gpu_only: true,
            ..RenderOptions::default()
        },
    )
    .expect("prepare");
    assert!(full.trees().cpu_wide && !gpu_only.trees().cpu_wide);
    assert_eq!(
        specula::tiles::scene_hash(&full),
        specula::tiles::scene_hash(&gpu_only),
        "what the device gets differs"
    );
    // The CPU falls back to the binary tree; both trees find the same hits here.
    let (a, _) = crate::common::cpu_render(&full, &|_| {});
    let (b, _) = crate::common::cpu_render(&gpu_only, &|_| {});
    assert_eq!(a.pixels, b.pixels);
    assert!(
        a.pixels.iter().any(|p| p.max_element() > 0.0),
        "the image is black"
    );
}

/// A scene prepared for the CPU alone has no wide tree, which the GPU backend refuses
/// with a message rather than tracing nothing; its tiles hash as those of a full
/// preparation, so that tiles from either backend merge.
#[test]
fn a_scene_prepared_for_the_cpu_alone_has_no_gpu_tree_and_hashes_the_same() {
    let scene = Scene::load(Path::new("tests/data/Duck/Duck.gltf")).expect("load");
    let options = |cpu_only| RenderOptions {
        width: Some(96),
        height: Some(64),
        cpu_only,
        ..RenderOptions::default()
    };
    let full = specula::prepare(&scene, &options(false)).expect("prepare");
    let cpu_only = specula::prepare(&scene, &options(true)).expect("prepare");
    assert!(full.trees().wide_nodes > 0 && cpu_only.trees().wide_nodes == 0);
    // The GPU's build time counts its conversion on top of the binary tree; without a
    // wide tree there is none.
    assert!(full.trees().gpu_build > std::time::Duration::ZERO);
    assert_eq!(cpu_only.trees().gpu_build, std::time::Duration::ZERO);
    assert!(cpu_only.trees().cpu_build > std::time::Duration::ZERO);
    assert_eq!(
        specula::tiles::scene_hash(&full),
        specula::tiles::scene_hash(&cpu_only)
    );
    let (a, _) = crate::common::cpu_render(&full, &|_| {});
    let (b, _) = crate::common::cpu_render(&cpu_only, &|_| {});
    assert_eq!(a.pixels, b.pixels);
    if let Ok(mut renderer) = specula::gpu::Renderer::new(&Default::default()) {
        let message = renderer.render(&cpu_only).unwrap_err().to_string();
        assert!(message.contains("CPU only"), "{message}");
    }
}

fn camera(index: usize) -> specula::scene::LoadOptions {
    specula::scene::LoadOptions {
        camera: Some(index),
        ..Default::default()
    }
}

// ---------------------------------------------------------------------------------------
// Environments.

#[test]
fn a_background_image_is_seen_where_rays_hit_nothing() {
    // A sky whose columns are red, green, blue and white from u = 0: an orthographic
    // camera looking down −z reads it at u = 0.5, half-way between the centres of the
    // green and blue columns (bilinear: their mean); the same image turned 90° about +y
    // shows u = 0.25 there, between red and green, and the intensity scales it.
    let dir = crate::common::TempDir::new("environment");
    let sky = image::Rgb32FImage::from_fn(4, 2, |x, _| {
        image::Rgb(
            [
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [0.0, 0.0, 1.0],
                [1.0, 1.0, 1.0],
            ][x as usize],
        )
    });
    sky.save(dir.path().join("sky.hdr")).unwrap();
    let scene_text = |extra: &str| {
        format!(
            "[camera]\nprojection = \"orthographic\"\nwidth = 8\nheight = 8\n\
             [render]\nbackground = \"sky.hdr\"\n{extra}\n\
             [[light]]\nposition = [0.0, 0.0, 1.0, 0.0]\n"
        )
    };
    let centre = |extra: &str| {
        dir.write("scene.toml", scene_text(extra));
        let scene = specula::Scene::load(&dir.path().join("scene.toml")).unwrap();
        let prepared = specula::prepare(&scene, &RenderOptions::default()).unwrap();
        crate::common::cpu_render(&prepared, &|_| {}).0.pixel(4, 4)
    };
    // RGBE keeps 1.0 as (255 + 0.5) / 256 · 2^0 ≈ 0.998; the bilinear filter between
    // the two rows of one column changes nothing.
    let near = |a: Vec3, b: Vec3| (a - b).abs().max_element() < 0.01;
    let ahead = centre("");
    assert!(near(ahead, Vec3::new(0.0, 0.5, 0.5)), "{ahead}");
    let turned = centre("background_rotation = 90.0\nbackground_intensity = 2.0");
    assert!(near(turned, Vec3::new(1.0, 1.0, 0.0)), "{turned}");
    dir.write(
        "colour.toml",
        "[render]\nbackground = [0.1, 0.2, 0.3]\nbackground_rotation = 10.0\n",
    );
    let refused = specula::Scene::load(&dir.path().join("colour.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        refused.contains("belong to a background image"),
        "{refused}"
    );
    dir.write("missing.toml", "[render]\nbackground = \"nowhere.hdr\"\n");
    let missing = specula::Scene::load(&dir.path().join("missing.toml"))
        .unwrap_err()
        .to_string();
    assert!(missing.contains("nowhere.hdr"), "{missing}");
}
