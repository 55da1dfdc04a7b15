//! The GPU backend against the CPU reference, on a matrix of scenes.
//!
//! The metric: both images are quantised to 8 bits as the PNG writer does, and per pixel
//! the largest channel difference is taken. The bar: at most 0.1% of pixels differ by
//! more than 2/255 and at most 0.01% by more than 8/255; and every pixel over 2/255 must
//! be one where the backends may legitimately disagree: the CPU sees a different primitive
//! or a different set of lit-and-visible lights somewhere in its 3×3 neighbourhood, along
//! any ray of the pixel's reflection/refraction tree (a silhouette or a shadow edge,
//! seen directly or in a mirror), where an ulp of difference can flip the outcome.
//! Beyond the bar, the RMSE over all channels must stay under 0.25 levels: the two
//! backends run the same float operations, so a systematic error (a term off by 2%)
//! shows there even while every pixel stays within 2/255.
//!
//! A failing comparison leaves both images and their heat map (the same code as
//! `specula diff`) in `target/gpu-vs-cpu/`.
//!
//! Every render runs with `VK_LAYER_KHRONOS_validation` when it is installed, and any
//! validation message fails the test. Without a Vulkan device the tests say loudly that
//! they skipped; under CI (`CI` set) a missing device is a failure.

use std::path::Path;
use std::sync::Mutex;

use crate::abi::HitKind;
use crate::abi::NO_MATERIAL;
use crate::compare::compare;
use crate::cpu::shading;
use crate::cpu::traverse::{self, Ray};
use crate::gpu::Renderer;
use crate::scene::{Scene, ShadingMode};
use crate::test_support::{load_scene, toml_scene};
use crate::{PreparedScene, RenderOptions, prepare};
use glam::Vec3;

/// One renderer for the whole file: pipelines are reused, and the validation layer's
/// start-up cost is paid once.
static RENDERER: Mutex<Option<Option<Renderer>>> = Mutex::new(None);

const WIDTH: u32 = 160;
const HEIGHT: u32 = 120;

fn with_renderer(f: impl FnOnce(&mut Renderer)) {
    let mut guard = RENDERER.lock().unwrap_or_else(|e| e.into_inner());
    let slot = guard
        .get_or_insert_with(|| crate::test_support::validated_gpu_renderer("the GPU-vs-CPU tests"));
    if let Some(renderer) = slot {
        if std::env::var_os("CI").is_some() {
            assert!(
                renderer.context().validation,
                "CI must run the GPU tests under VK_LAYER_KHRONOS_validation (vulkan-validationlayers)"
            );
        }
        f(renderer)
    }
}

/// What the CPU sees at a pixel centre: every primitive of the pixel's ray tree
/// (camera, reflected and refracted rays, to `max_depth`), and which lights reach each hit.
/// `vertex_colors` is the scene's Gouraud pass.
fn signature(
    scene: &PreparedScene,
    vertex_colors: &[[Vec3; 2]],
    x: u32,
    y: u32,
) -> Vec<(HitKind, u32, u64)> {
    let mut out = Vec::new();
    let mut pending = vec![(crate::cpu::primary_ray(scene, x, y, 0.5, 0.5), 0u32)];
    let pixel = y * scene.width() + x;
    let mut node = 0;
    while let Some((ray, depth)) = pending.pop() {
        let seed = crate::cpu::sampling::shading_seed(pixel, 0, node);
        node += 1;
        let hit = traverse::closest_hit(scene, &ray, f32::INFINITY);
        if hit.kind == HitKind::None {
            out.push((HitKind::None, 0, 0));
            continue;
        }
        let s = shading::surface_at(scene, &ray, &hit, vertex_colors);
        let p = s.hit_point;
        let origin = p + s.offset_normal * shading::shadow_offset(p);
        // Every shadow ray of every light sample, folded into one word.
        let mut mask = 0u64;
        for (i, light) in scene.lights.iter().enumerate() {
            for sample in 0..light.samples {
                let (l, distance, factor) = shading::light_sample(light, i as u32, p, seed, sample);
                let visible = factor > 0.0
                    && !traverse::any_hit(
                        scene,
                        &Ray {
                            origin,
                            direction: l,
                        },
                        distance,
                    );
                mask = mask.rotate_left(1) ^ visible as u64;
            }
        }
        out.push((hit.kind, hit.index, mask));
        if depth < scene.frame.max_depth {
            let material = &scene.materials[s.material as usize];
            let (kr, kt, refracted) =
                shading::split_weights(material, s.n, ray.direction, s.entering);
            let offset = s.offset_normal * shading::shadow_offset(p);
            if let Some(t) = refracted.filter(|_| kt.max_element() > 0.0) {
                pending.push((
                    Ray {
                        origin: p - offset,
                        direction: t.normalize(),
                    },
                    depth + 1,
                ));
            }
            if kr.max_element() > 0.0 {
                let d = ray.direction;
                let r = (d - 2.0 * d.dot(s.n) * s.n).normalize();
                pending.push((
                    Ray {
                        origin: p + offset,
                        direction: r,
                    },
                    depth + 1,
                ));
            }
        }
    }
    out
}

/// Whether pixel `index` is on a silhouette or shadow edge as the CPU sees it.
fn is_edge(scene: &PreparedScene, vertex_colors: &[[Vec3; 2]], index: usize) -> bool {
    let (w, h) = (scene.width() as i64, scene.height() as i64);
    let (x, y) = (index as i64 % w, index as i64 / w);
    let centre = signature(scene, vertex_colors, x as u32, y as u32);
    // Gouraud colours come from vertices: a shadow edge there moves with the vertices.
    if centre[0].0 == HitKind::Triangle {
        let tri = &scene.triangles[centre[0].1 as usize];
        let indices = scene.triangle_indices[tri.scene_index as usize].vertices;
        if indices
            .iter()
            .any(|&v| scene.vertex_materials[v as usize] != NO_MATERIAL)
        {
            return true;
        }
    }
    for dy in -1..=1 {
        for dx in -1..=1 {
            let (nx, ny) = (x + dx, y + dy);
            if nx < 0 || ny < 0 || nx >= w || ny >= h {
                continue;
            }
            if signature(scene, vertex_colors, nx as u32, ny as u32) != centre {
                return true;
            }
        }
    }
    false
}

/// Renders `scene` on both backends and holds them to the bar.
fn check(name: &str, scene: &Scene, options: RenderOptions) {
    let options = RenderOptions {
        width: options.width.or(Some(WIDTH)),
        height: options.height.or(Some(HEIGHT)),
        ..options
    };
    let prepared = prepare(scene, &options).unwrap_or_else(|e| panic!("{name}: {e}"));
    let (cpu, _) = crate::cpu::render(&prepared, &|_| {});
    with_renderer(|renderer| {
        let (gpu, _) = renderer
            .render(&prepared)
            .unwrap_or_else(|e| panic!("{name}: GPU render failed: {e}"));
        crate::test_support::assert_no_validation_messages(name);
        let srgb = scene.render.srgb;
        let c = compare(&gpu, &cpu, srgb, &[2, 8]);
        let over_2 = c.fraction_over(2);
        let over_8 = c.fraction_over(8);
        let vertex_colors = crate::cpu::vertex_pass(&prepared);
        let stray: Vec<usize> = c
            .pixels_over(2)
            .iter()
            .copied()
            .filter(|&i| !is_edge(&prepared, &vertex_colors, i))
            .collect();
        let report = format!(
            "{name}: max difference {}/255, {:.4}% over 2/255, {:.4}% over 8/255, RMSE {:.4}, {} off-edge pixels over 2/255 (first: {:?})",
            c.max_difference,
            100.0 * over_2,
            100.0 * over_8,
            c.rmse,
            stray.len(),
            stray
                .first()
                .map(|&i| (i as u32 % prepared.width(), i as u32 / prepared.width()))
        );
        eprintln!("{report}");
        let passed = over_2 <= 0.001 && over_8 <= 0.0001 && stray.is_empty() && c.rmse <= 0.25;
        if !passed {
            leave_evidence(name, &gpu, &cpu, srgb);
        }
        assert!(over_2 <= 0.001, "{report}");
        assert!(over_8 <= 0.0001, "{report}");
        assert!(stray.is_empty(), "{report}");
        assert!(c.rmse <= 0.25, "{report}");
        // The images are not both blank: the bar would be met trivially.
        let lit = cpu
            .pixels
            .iter()
            .filter(|p| {
                (**p - Vec3::from(prepared.frame.background))
                    .abs()
                    .max_element()
                    > 0.01
            })
            .count();
        assert!(
            name.starts_with("empty") || lit > 0,
            "{name}: the CPU image is only background"
        );
    });
}

/// For a failing comparison: both images and the heat map of `specula diff` under
/// `target/gpu-vs-cpu/`, for the reader.
fn leave_evidence(name: &str, gpu: &crate::Image, cpu: &crate::Image, srgb: bool) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/gpu-vs-cpu");
    let _ = std::fs::create_dir_all(&dir);
    let stem: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    let to_unit = |image: &crate::Image| -> Vec<f32> {
        image
            .to_rgb8(srgb)
            .iter()
            .map(|&v| v as f32 / 255.0)
            .collect()
    };
    let report = crate::compare::diff_rgb(&to_unit(gpu), &to_unit(cpu), gpu.width, gpu.height, 2.0);
    let heat = crate::compare::heatmap(&report, 2.0, &to_unit(cpu));
    let _ = crate::image_io::write_rgb8_png(
        &dir.join(format!("{stem}.heatmap.png")),
        gpu.width,
        gpu.height,
        &heat,
    );
    let _ = crate::image_io::write_png(&dir.join(format!("{stem}.gpu.png")), gpu, srgb);
    let _ = crate::image_io::write_png(&dir.join(format!("{stem}.cpu.png")), cpu, srgb);
    eprintln!("{name}: images and heat map left in {}", dir.display());
}

/// A sphere over a plane with one light, the light given as TOML.
fn lit_scene(light: &str, extra: &str) -> Scene {
    toml_scene(&format!(
        r#"
        [camera]
        eye = [0.0, 2.5, 6.0]
        target = [0.0, 0.5, 0.0]
        [[material]]
        name = "shiny"
        diffuse = [0.7, 0.3, 0.2]
        specular = [0.8, 0.8, 0.8]
        shininess = 30.0
        [[plane]]
        normal = [0.0, 1.0, 0.0]
        [[sphere]]
        center = [0.0, 1.0, 0.0]
        radius = 1.0
        material = "shiny"
        [[mesh]]
        uv_sphere = {{ center = [-2.2, 0.8, 0.5], radius = 0.8, slices = 12, stacks = 8 }}
        material = "shiny"
        [[light]]
        {light}
        {extra}
        "#
    ))
}

#[test]
fn default_scene() {
    let scene = crate::scene::builtin::default_scene().unwrap();
    check("default", &scene, RenderOptions::default());
    check(
        "default 320x180",
        &scene,
        RenderOptions {
            width: Some(320),
            height: Some(180),
            ..RenderOptions::default()
        },
    );
}

#[test]
fn default_scene_in_each_shading_mode() {
    let scene = crate::scene::builtin::default_scene().unwrap();
    for mode in [ShadingMode::Flat, ShadingMode::Gouraud, ShadingMode::Phong] {
        check(
            &format!("default {mode:?}"),
            &scene,
            RenderOptions {
                shading: Some(mode),
                ..RenderOptions::default()
            },
        );
    }
}

#[test]
fn default_scene_as_opengl_lights_it_by_default() {
    // One-sided lighting and a viewer at infinity, OpenGL's defaults: the glass sphere's
    // refracted rays see back faces, lit with their front normals.
    let mut scene = crate::scene::builtin::default_scene().unwrap();
    scene.render.two_side = false;
    scene.render.local_viewer = false;
    for mode in [ShadingMode::Flat, ShadingMode::Gouraud, ShadingMode::Phong] {
        check(
            &format!("default, OpenGL's light model defaults, {mode:?}"),
            &scene,
            RenderOptions {
                shading: Some(mode),
                ..RenderOptions::default()
            },
        );
    }
}

#[test]
fn light_types() {
    check(
        "directional",
        &lit_scene("position = [1.0, 2.0, 1.5, 0.0]", ""),
        RenderOptions::default(),
    );
    check(
        "point",
        &lit_scene(
            "position = [2.0, 4.0, 3.0, 1.0]\nambient = [0.1, 0.1, 0.1]",
            "",
        ),
        RenderOptions::default(),
    );
    check(
        "spot",
        &lit_scene(
            "position = [0.0, 5.0, 1.0, 1.0]\nspot_direction = [0.0, -1.0, -0.2]\nspot_cutoff = 25.0\nspot_exponent = 8.0\nambient = [0.2, 0.2, 0.2]",
            "",
        ),
        RenderOptions::default(),
    );
}

#[test]
fn attenuation_terms() {
    for (name, terms) in [
        ("constant", "constant_attenuation = 2.0"),
        (
            "linear",
            "constant_attenuation = 0.0\nlinear_attenuation = 0.4",
        ),
        (
            "quadratic",
            "constant_attenuation = 0.0\nquadratic_attenuation = 0.08",
        ),
    ] {
        check(
            &format!("attenuation {name}"),
            &lit_scene(&format!("position = [1.5, 3.5, 2.5, 1.0]\n{terms}"), ""),
            RenderOptions::default(),
        );
    }
}

#[test]
fn specular_models_and_settings() {
    let light = "position = [1.0, 2.0, 2.0, 0.0]";
    check(
        "blinn",
        &lit_scene(light, "[render]\nspecular_model = \"blinn\""),
        RenderOptions::default(),
    );
    check(
        "no shadows",
        &lit_scene(light, "[render]\nshadows = false"),
        RenderOptions::default(),
    );
    check(
        "viewer at infinity",
        &lit_scene(light, "[render]\nlocal_viewer = false"),
        RenderOptions::default(),
    );
    check(
        "srgb, 4 spp",
        &lit_scene(light, "[render]\nsrgb = true"),
        RenderOptions {
            spp: Some(4),
            ..RenderOptions::default()
        },
    );
}

#[test]
fn reflection_and_refraction() {
    let glass_scene = |fresnel: bool, ior: f32| {
        toml_scene(&format!(
            r#"
            [camera]
            eye = [0.0, 2.0, 6.0]
            target = [0.0, 0.8, 0.0]
            [[material]]
            name = "glass"
            ambient = [0.0, 0.0, 0.0]
            diffuse = [0.0, 0.0, 0.0]
            specular = [0.9, 0.9, 0.9]
            shininess = 100.0
            transparency = [0.9, 0.95, 0.9]
            reflectivity = [0.05, 0.05, 0.05]
            ior = {ior}
            fresnel = {fresnel}
            [[material]]
            name = "mirror"
            diffuse = [0.1, 0.1, 0.1]
            reflectivity = [0.8, 0.8, 0.9]
            [[material]]
            name = "checker"
            diffuse = [0.8, 0.5, 0.2]
            [[plane]]
            normal = [0.0, 1.0, 0.0]
            material = "checker"
            [[plane]]
            normal = [0.0, 0.0, 1.0]
            d = 3.0
            material = "mirror"
            [[sphere]]
            center = [0.0, 1.0, 0.0]
            radius = 1.0
            material = "glass"
            [[mesh]]
            uv_sphere = {{ center = [-2.0, 0.7, -0.5], radius = 0.7, slices = 16, stacks = 10 }}
            material = "glass"
            [[light]]
            position = [2.0, 5.0, 4.0, 1.0]
            "#
        ))
    };
    check(
        "glass with fresnel",
        &glass_scene(true, 1.5),
        RenderOptions::default(),
    );
    check(
        "glass without fresnel",
        &glass_scene(false, 1.33),
        RenderOptions::default(),
    );
    check(
        "glass, max_depth 16",
        &glass_scene(true, 2.4),
        RenderOptions {
            max_depth: Some(16),
            ..RenderOptions::default()
        },
    );
    // A high dynamic range sky seen past the glass and in the mirror.
    let dir = tempfile::tempdir().unwrap();
    let sky = image::Rgb32FImage::from_fn(64, 32, |x, y| {
        image::Rgb([x as f32 / 16.0, y as f32 / 32.0, 0.5 + ((x + y) % 7) as f32])
    });
    let path = dir.path().join("sky.hdr");
    sky.save(&path).unwrap();
    let mut scene = glass_scene(true, 1.5);
    scene.set_environment(&path, 30.0, 1.5).unwrap();
    check("glass under a sky", &scene, RenderOptions::default());
}

#[test]
fn area_lights_and_soft_shadows() {
    let scene = toml_scene(
        r#"
        [camera]
        eye = [0.0, 3.0, 6.0]
        target = [0.0, 0.5, 0.0]
        [[plane]]
        normal = [0.0, 1.0, 0.0]
        [[sphere]]
        center = [0.0, 1.0, 0.0]
        radius = 1.0
        [[mesh]]
        uv_sphere = { center = [-2.2, 0.6, 0.5], radius = 0.6, slices = 12, stacks = 8 }
        shading = "flat"
        [[mesh]]
        uv_sphere = { center = [2.2, 0.6, 0.5], radius = 0.6, slices = 12, stacks = 8 }
        shading = "gouraud"
        [[area_light]]
        shape = "rect"
        corner = [-1.0, 4.0, -1.0]
        edge_u = [2.0, 0.0, 0.0]
        edge_v = [0.0, 0.0, 2.0]
        samples = 16
        [[area_light]]
        shape = "sphere"
        center = [3.0, 2.0, 2.0]
        radius = 0.5
        samples = 9
        diffuse = [0.3, 0.3, 0.6]
        "#,
    );
    check("area lights", &scene, RenderOptions::default());
    check(
        "area lights, 4 spp",
        &scene,
        RenderOptions {
            spp: Some(4),
            ..RenderOptions::default()
        },
    );
}

#[test]
fn orthographic_and_empty() {
    check(
        "orthographic",
        &toml_scene(
            r#"
            [camera]
            projection = "orthographic"
            half_height = 2.0
            eye = [0.0, 3.0, 5.0]
            [[sphere]]
            center = [0.0, 0.0, 0.0]
            radius = 1.0
            [[plane]]
            normal = [0.0, 1.0, 0.0]
            d = 1.0
            [[light]]
            position = [2.0, 3.0, 1.0, 1.0]
            "#,
        ),
        RenderOptions::default(),
    );
    check(
        "empty",
        &toml_scene("[render]\nbackground = [0.2, 0.3, 0.4]"),
        RenderOptions::default(),
    );
}

/// Past `ANALYTIC_SPHERES` spheres, or `ANALYTIC_PLANES` planes, the kernels loop over
/// that kind in its texel buffer instead of the uniform block: the default scene with a
/// row of small spheres behind it, then with walls and a ceiling around it.
#[test]
fn more_spheres_or_planes_than_the_uniform_block_holds() {
    use crate::abi::{ANALYTIC_PLANES, ANALYTIC_SPHERES};
    use crate::scene::{Plane, Sphere};
    let mut spheres = crate::scene::builtin::default_scene().unwrap();
    let extra = ANALYTIC_SPHERES + 2 - spheres.spheres.len();
    for i in 0..extra {
        spheres.spheres.push(Sphere {
            center: Vec3::new(-4.0 + 8.0 * i as f32 / extra as f32, 0.4, -5.5),
            radius: 0.4,
            material: i as u32 % spheres.materials.len() as u32,
        });
    }
    check(
        "spheres past the uniform block",
        &spheres,
        RenderOptions::default(),
    );

    let mut planes = crate::scene::builtin::default_scene().unwrap();
    let walls = [
        (Vec3::Z, 9.0),
        (Vec3::NEG_Z, 14.0),
        (Vec3::X, 9.0),
        (Vec3::NEG_X, 9.0),
        (Vec3::NEG_Y, 12.0),
        (Vec3::new(1.0, 0.0, 1.0).normalize(), 12.0),
        (Vec3::new(-1.0, 0.0, 1.0).normalize(), 12.0),
        (Vec3::new(1.0, -1.0, -1.0).normalize(), 16.0),
    ];
    for (i, (normal, d)) in walls.into_iter().enumerate() {
        planes.planes.push(Plane {
            normal,
            d,
            material: i as u32 % planes.materials.len() as u32,
        });
    }
    assert!(planes.planes.len() > ANALYTIC_PLANES);
    check(
        "planes past the uniform block",
        &planes,
        RenderOptions::default(),
    );
}

#[test]
fn gltf_samples() {
    for path in [
        "tests/data/Box/Box.gltf",
        "tests/data/Duck/Duck.gltf",
        "tests/data/Lights/LightsPoint.gltf",
        "tests/data/Lights/LightsSpot.gltf",
        "tests/data/FlightHelmet/FlightHelmet.gltf",
        "tests/data/NormalTangentTest/NormalTangentTest.gltf",
        "tests/data/AlphaBlendModeTest/AlphaBlendModeTest.gltf",
        "tests/data/TextureTransformTest/TextureTransformTest.gltf",
        "tests/data/obj/scene.toml",
    ] {
        check(path, &load_scene(path), RenderOptions::default());
    }
    for camera in [0, 1] {
        let options = crate::scene::LoadOptions {
            camera: Some(camera),
            ..Default::default()
        };
        let scene = crate::Scene::load_with(Path::new("tests/data/Cameras/Cameras.gltf"), &options)
            .unwrap();
        check(
            &format!("Cameras camera {camera}"),
            &scene,
            RenderOptions::default(),
        );
    }
}

#[test]
fn million_triangles() {
    let path = "tests/data/MetalRoughSpheresNoTextures/MetalRoughSpheresNoTextures.gltf";
    check(path, &load_scene(path), RenderOptions::default());
}
