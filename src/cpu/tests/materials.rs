//! glTF's material inputs on the CPU against answers worked out by hand: emissive,
//! metallic-roughness, occlusion and normal textures, coverage (cut-outs and blending),
//! single-sided faces, the camera's near and far distances and the headlight. The GPU
//! is held to the same images in `gpu::tests::vs_cpu`.

use glam::{Vec2, Vec3, Vec4};

use crate::abi::Aov;
use crate::scene::{
    AlphaMode, Camera, Filter, Light, LightKind, Material, MaterialMaps, Mesh, Pbr, Projection,
    Scene, TexelEncoding, Texture, TextureRef, Wrap,
};
use crate::{RenderOptions, prepare};

const SIZE: u32 = 32;

/// A square of side 2 in the plane z = `z`, facing +z, with UVs from (0, 0) at the top
/// left to (1, 1), tangent +x.
fn quad(z: f32, material: u32) -> Mesh {
    Mesh {
        name: "quad".into(),
        positions: vec![
            Vec3::new(-1.0, 1.0, z),
            Vec3::new(1.0, 1.0, z),
            Vec3::new(1.0, -1.0, z),
            Vec3::new(-1.0, -1.0, z),
        ],
        normals: vec![Vec3::Z; 4],
        uvs: vec![Vec2::ZERO, Vec2::X, Vec2::ONE, Vec2::Y],
        tangents: vec![Vec4::new(1.0, 0.0, 0.0, 1.0); 4],
        indices: vec![[0, 1, 2], [0, 2, 3]],
        material,
        ..Mesh::default()
    }
}

/// A 2 × 1 texture of two RGBA8 texels, read nearest: `left` over u < 0.5, `right` over
/// the rest.
fn two_texels(left: u32, right: u32, encoding: TexelEncoding) -> Texture {
    Texture {
        name: "two texels".into(),
        width: 2,
        height: 1,
        texels: vec![left, right].into(),
        encoding,
        wrap_s: Wrap::ClampToEdge,
        wrap_t: Wrap::ClampToEdge,
        filter: Filter::Nearest,
    }
}

/// An orthographic view down −z of the square [-1, 1]², no lights, nothing ambient.
fn dark_scene() -> Scene {
    let mut scene = Scene {
        width: SIZE,
        height: SIZE,
        camera: Camera {
            eye: Vec3::new(0.0, 0.0, 5.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            projection: Projection::Orthographic { half_height: 1.0 },
            ..Camera::default()
        },
        ..Scene::default()
    };
    scene.render.global_ambient = Vec3::ZERO;
    scene.render.shadows = false;
    scene
}

fn render(scene: &Scene) -> crate::Image {
    let prepared = prepare(scene, &RenderOptions::default()).unwrap();
    crate::cpu::render(&prepared, &|_| {}).0
}

fn near(a: Vec3, b: Vec3, tolerance: f32) -> bool {
    (a - b).abs().max_element() <= tolerance
}

#[test]
fn an_emissive_texture_multiplies_the_emissive_factor() {
    // White factor, a texture black on the left and sRGB 188 (linear 0.5029) on the right:
    // the left half is black, not white.
    let mut scene = dark_scene();
    scene
        .textures
        .push(two_texels(0xff00_0000, 0xffbc_bcbc, TexelEncoding::Srgb8));
    scene.materials.push(Material {
        emission: Vec3::ONE,
        maps: MaterialMaps {
            emission: Some(TextureRef::new(0)),
            ..MaterialMaps::NONE
        },
        ..Material::default()
    });
    scene.meshes.push(quad(0.0, 1));
    let image = render(&scene);
    assert_eq!(image.pixel(4, 16), Vec3::ZERO);
    assert!(near(image.pixel(28, 16), Vec3::splat(0.502_886), 1e-5));
}

#[test]
fn metalness_and_roughness_come_from_the_texture_per_texel() {
    // Base colour (0.8, 0.4, 0.2), factors metallic 1 and roughness 1. The left texel
    // (B = 255, G = 0) makes a smooth metal: a mirror of the base colour with no diffuse
    // lobe; the right (B = 0, G = 255) a rough dielectric, all diffuse. Under a white
    // global ambient of 1 the pixel is the ambient term, `base`, plus for the mirror what
    // it reflects: the black background.
    let base = Vec3::new(0.8, 0.4, 0.2);
    let mut scene = dark_scene();
    scene.render.global_ambient = Vec3::ONE;
    scene
        .textures
        .push(two_texels(0x00ff_0000, 0x0000_ff00, TexelEncoding::Linear8));
    scene.materials.push(Material {
        ambient: base,
        diffuse: base,
        maps: MaterialMaps {
            metallic_roughness: Some(TextureRef::new(0)),
            pbr: Some(Pbr {
                base_color: base,
                metallic: 1.0,
                roughness: 1.0,
                transmission: 0.0,
            }),
            ..MaterialMaps::NONE
        },
        ..Material::default()
    });
    scene.meshes.push(quad(0.0, 1));
    let prepared = prepare(&scene, &RenderOptions::default()).unwrap();
    let albedo = crate::cpu::render_aov(&prepared, Aov::Albedo);
    assert_eq!(
        albedo.pixel(4, 16),
        Vec3::ZERO,
        "a smooth metal has no diffuse"
    );
    assert!(near(albedo.pixel(28, 16), base, 1e-6));
    let image = crate::cpu::render(&prepared, &|_| {}).0;
    assert!(near(image.pixel(4, 16), base, 1e-6));
    assert!(near(image.pixel(28, 16), base, 1e-6));
    // The mirror reflects a red sphere behind the camera's view into the left half only.
    scene.spheres.push(crate::scene::Sphere {
        center: Vec3::new(0.0, 0.0, 50.0),
        radius: 40.0,
        material: 2,
    });
    scene.materials.push(Material {
        emission: Vec3::X,
        ambient: Vec3::ZERO,
        diffuse: Vec3::ZERO,
        ..Material::default()
    });
    let image = render(&scene);
    assert!(
        near(image.pixel(4, 16), base + base * Vec3::X, 1e-5),
        "{}",
        image.pixel(4, 16)
    );
    assert!(near(image.pixel(28, 16), base, 1e-6));
}

#[test]
fn occlusion_scales_the_ambient_term_by_its_strength() {
    // R = 0 on the left, 255 on the right; strength 0.5: ambient × 0.5 on the left.
    let mut scene = dark_scene();
    scene.render.global_ambient = Vec3::ONE;
    scene
        .textures
        .push(two_texels(0xff00_0000, 0xff00_00ff, TexelEncoding::Linear8));
    scene.materials.push(Material {
        ambient: Vec3::splat(0.6),
        maps: MaterialMaps {
            occlusion: Some(TextureRef::new(0)),
            occlusion_strength: 0.5,
            ..MaterialMaps::NONE
        },
        ..Material::default()
    });
    scene.meshes.push(quad(0.0, 1));
    let image = render(&scene);
    assert!(near(image.pixel(4, 16), Vec3::splat(0.3), 1e-6));
    assert!(near(image.pixel(28, 16), Vec3::splat(0.6), 1e-6));
}

#[test]
fn a_normal_map_turns_the_normal_in_the_tangent_frame() {
    // A texel (R, G, B) = (204, 128, 230) encodes the tangent-space normal
    // (0.6, 0.00392, 0.80392); with scale 0.5, X and Y halve. The quad's tangent is +x,
    // its normal +z and its bitangent cross(n, t) = +y.
    let mut scene = dark_scene();
    let texel = 0xff00_0000 | (230 << 16) | (128 << 8) | 204;
    scene
        .textures
        .push(two_texels(texel, texel, TexelEncoding::Linear8));
    scene.materials.push(Material {
        maps: MaterialMaps {
            normal: Some(TextureRef::new(0)),
            normal_scale: 0.5,
            ..MaterialMaps::NONE
        },
        ..Material::default()
    });
    scene.meshes.push(quad(0.0, 1));
    let decode = |byte: f32| byte / 255.0 * 2.0 - 1.0;
    let expected = Vec3::new(decode(204.0) * 0.5, decode(128.0) * 0.5, decode(230.0)).normalize();
    let prepared = prepare(&scene, &RenderOptions::default()).unwrap();
    let normals = crate::cpu::render_aov(&prepared, Aov::Normal);
    for (x, y) in [(3, 3), (16, 16), (28, 20)] {
        assert!(
            near(normals.pixel(x, y), expected, 1e-5),
            "{}",
            normals.pixel(x, y)
        );
    }
    // A left-handed frame (w = −1) turns the bitangent: Y flips.
    for t in &mut scene.meshes[0].tangents {
        t.w = -1.0;
    }
    let prepared = prepare(&scene, &RenderOptions::default()).unwrap();
    let flipped = crate::cpu::render_aov(&prepared, Aov::Normal).pixel(16, 16);
    assert!(
        near(flipped, expected * Vec3::new(1.0, -1.0, 1.0), 1e-5),
        "{flipped}"
    );
}

/// A red emissive backdrop at z = −1 behind a grey emissive square at z = 0 whose
/// coverage is `alpha` in `mode`.
fn covered(alpha: f32, mode: AlphaMode) -> Scene {
    let mut scene = dark_scene();
    scene.materials.push(Material {
        emission: Vec3::splat(0.5),
        ambient: Vec3::ZERO,
        diffuse: Vec3::ZERO,
        maps: MaterialMaps {
            alpha,
            alpha_mode: mode,
            ..MaterialMaps::NONE
        },
        ..Material::default()
    });
    scene.materials.push(Material {
        emission: Vec3::X,
        ambient: Vec3::ZERO,
        diffuse: Vec3::ZERO,
        ..Material::default()
    });
    scene.meshes.push(quad(0.0, 1));
    let mut backdrop = quad(-1.0, 2);
    for p in &mut backdrop.positions {
        *p *= Vec3::new(3.0, 3.0, 1.0);
    }
    scene.meshes.push(backdrop);
    scene
}

#[test]
fn coverage_cuts_out_or_blends() {
    let grey = Vec3::splat(0.5);
    let centre = |scene: &Scene| render(scene).pixel(16, 16);
    assert_eq!(centre(&covered(0.3, AlphaMode::Opaque)), grey);
    assert_eq!(
        centre(&covered(0.3, AlphaMode::Mask { cutoff: 0.5 })),
        Vec3::X
    );
    assert_eq!(centre(&covered(0.7, AlphaMode::Mask { cutoff: 0.5 })), grey);
    // Blended: a quarter of the grey, three quarters of the red behind it.
    let blended = centre(&covered(0.25, AlphaMode::Blend));
    assert!(
        near(blended, 0.25 * grey + 0.75 * Vec3::X, 1e-6),
        "{blended}"
    );
}

#[test]
fn shadows_pass_cut_outs_and_are_lightened_by_blending() {
    // A white light straight above the backdrop, the square between them: the
    // backdrop's centre is lit through a cut-out fully, through a blended square of
    // alpha 0.25 by three quarters, and not through an opaque one.
    let lit = |mode: AlphaMode| {
        let mut scene = covered(0.25, mode);
        scene.render.shadows = true;
        scene.materials[2] = Material {
            ambient: Vec3::ZERO,
            diffuse: Vec3::ONE,
            ..Material::default()
        };
        scene.lights.push(Light {
            kind: LightKind::Directional { direction: Vec3::Z },
            ..Light::default()
        });
        // Look at the backdrop from the side so that the square does not hide it.
        scene.camera.eye = Vec3::new(0.0, -5.0, -0.5);
        scene.camera.target = Vec3::new(0.0, 0.0, -1.0);
        scene.camera.up = Vec3::Z;
        let prepared = prepare(&scene, &RenderOptions::default()).unwrap();
        crate::cpu::render_aov(&prepared, Aov::Shadow).pixel(16, 16)
    };
    assert_eq!(lit(AlphaMode::Opaque), Vec3::ZERO);
    assert_eq!(lit(AlphaMode::Mask { cutoff: 0.5 }), Vec3::ONE);
    assert!(near(lit(AlphaMode::Blend), Vec3::splat(0.75), 1e-6));
}

#[test]
fn back_faces_of_single_sided_materials_are_not_seen() {
    // The grey square turned away from the camera: seen when double-sided, the red
    // backdrop seen through it when single-sided.
    let mut scene = covered(1.0, AlphaMode::Opaque);
    for n in &mut scene.meshes[0].normals {
        *n = -Vec3::Z;
    }
    let grey = Vec3::splat(0.5);
    assert_eq!(render(&scene).pixel(16, 16), grey);
    scene.materials[1].maps.double_sided = false;
    assert_eq!(render(&scene).pixel(16, 16), Vec3::X);
}

#[test]
fn camera_rays_start_at_near_and_end_at_far() {
    // The grey square is 5 from the eye, the backdrop 6.
    let mut scene = covered(1.0, AlphaMode::Opaque);
    let centre = |scene: &Scene| render(scene).pixel(16, 16);
    assert_eq!(centre(&scene), Vec3::splat(0.5));
    scene.camera.near = 5.5;
    assert_eq!(centre(&scene), Vec3::X);
    scene.camera.far = 5.9;
    assert_eq!(centre(&scene), Vec3::ZERO);
    // In perspective, along the view axis: the centre ray meets the square at 5.
    scene.camera.projection = Projection::Perspective { fov_y_deg: 30.0 };
    scene.camera.far = f32::INFINITY;
    scene.camera.near = 4.9;
    assert_eq!(centre(&scene), Vec3::splat(0.5));
    scene.camera.near = 5.1;
    assert_eq!(centre(&scene), Vec3::X);
}

#[test]
fn the_headlight_lights_what_the_eye_sees_inside_an_enclosure() {
    // A sphere seen from inside a larger one: a directional light from the eye's side
    // is blocked by the enclosure; the headlight, at the eye, is not.
    let mut scene = dark_scene();
    scene.render.shadows = true;
    scene.camera.projection = Projection::Perspective { fov_y_deg: 40.0 };
    scene.spheres.push(crate::scene::Sphere {
        center: Vec3::ZERO,
        radius: 1.0,
        material: 0,
    });
    scene
        .meshes
        .push(crate::scene::uv_sphere(Vec3::ZERO, 20.0, 32, 16));
    scene
        .lights
        .push(crate::scene::gltf::headlight(&scene.camera));
    let lit = render(&scene).pixel(16, 16);
    // Diffuse 0.8 of a white light nearly head on (the pixel's centre is half a pixel
    // off the axis), nothing ambient.
    assert!(near(lit, Vec3::splat(0.8), 5e-3), "{lit}");
    scene.lights[0] = Light {
        kind: LightKind::Directional { direction: Vec3::Z },
        ..Light::default()
    };
    assert_eq!(render(&scene).pixel(16, 16), Vec3::ZERO);
}

#[test]
fn rays_that_hit_nothing_see_the_environment_in_their_direction() {
    // Four texels around the horizon, read nearest: a camera ray along −z reads u = 0.5,
    // the third texel; turned 90° the image brings the second one there. A mirror facing
    // the camera sends rays back along +z, to u = 0 (the first texel).
    let mut scene = dark_scene();
    let texels = [0xff00_00ff, 0xff00_ff00, 0xffff_0000, 0xffff_ffff];
    scene.textures.push(Texture {
        name: "sky".into(),
        width: 4,
        height: 1,
        texels: texels.to_vec().into(),
        encoding: TexelEncoding::Linear8,
        wrap_s: Wrap::Repeat,
        wrap_t: Wrap::ClampToEdge,
        filter: Filter::Nearest,
    });
    scene.render.environment = Some(crate::scene::Environment {
        texture: 0,
        rotation_deg: 0.0,
        intensity: 2.0,
    });
    let centre = |scene: &Scene| render(scene).pixel(16, 16);
    assert_eq!(centre(&scene), Vec3::new(0.0, 0.0, 2.0));
    scene.render.environment.as_mut().unwrap().rotation_deg = 90.0;
    assert_eq!(centre(&scene), Vec3::new(0.0, 2.0, 0.0));
    scene.render.environment.as_mut().unwrap().rotation_deg = 0.0;
    scene.materials.push(Material {
        ambient: Vec3::ZERO,
        diffuse: Vec3::ZERO,
        reflectivity: Vec3::ONE,
        ..Material::default()
    });
    scene.meshes.push(quad(0.0, 1));
    assert_eq!(centre(&scene), Vec3::new(2.0, 0.0, 0.0));
}

// ---------------------------------------------------------------------------------------
// Khronos's conformance models, against what their own data says a correct render shows.

/// Renders `aov` of a glTF sample at `size` × `size` on the CPU.
fn sample_aov(scene: &Scene, size: u32, aov: Aov) -> crate::Image {
    let options = RenderOptions {
        width: Some(size),
        height: Some(size),
        ..RenderOptions::default()
    };
    crate::cpu::render_aov(&prepare(scene, &options).unwrap(), aov)
}

#[test]
fn alpha_cutoffs_keep_the_share_of_the_quad_the_texture_covers() {
    // Each cut-off quad shows the labels texture over u in [0.125, 0.675] and v in
    // [0.05, 0.985]: the share of its pixels that survive is the share of those texels
    // whose alpha reaches the cutoff (the oracle: the image's own alpha, counted), up to
    // the perspective's slight foreshortening. The blended quad loses none.
    let path = std::path::Path::new("tests/data/AlphaBlendModeTest/AlphaBlendModeTest.gltf");
    let scene = Scene::load(path).unwrap();
    let labels = image::open("tests/data/AlphaBlendModeTest/AlphaBlendLabels.png")
        .unwrap()
        .into_rgba8();
    let (w, h) = labels.dimensions();
    let texel_share = |cutoff: f32| {
        let (mut kept, mut all) = (0u32, 0u32);
        for y in (0.05 * h as f32) as u32..(0.985 * h as f32) as u32 {
            for x in (0.125 * w as f32) as u32..(0.675 * w as f32) as u32 {
                all += 1;
                kept += u32::from(labels.get_pixel(x, y)[3] as f32 / 255.0 >= cutoff);
            }
        }
        kept as f32 / all as f32
    };
    // Scene-order triangles of the mesh named `name`.
    let triangles_of = |scene: &Scene, name: &str| {
        let mut first = 0;
        let mut range = None;
        for mesh in &scene.meshes {
            let n = mesh.indices.len() as u32;
            if mesh.name == name {
                range = Some(first..first + n);
            }
            first += n;
        }
        range.unwrap_or_else(|| panic!("no mesh {name}"))
    };
    let pixels_of = |scene: &Scene, name: &str| {
        let range = triangles_of(scene, name);
        let ids = sample_aov(scene, 768, Aov::Primitive);
        ids.pixels
            .iter()
            .filter(|p| p.x == 1.0 && range.contains(&(p.y as u32)))
            .count() as f32
    };
    for (mesh, material, cutoff) in [
        ("TestCutoff25Mesh", "MatCutoff25", 0.25),
        ("TestCutoffDefaultMesh", "MatCutoffDefault", 0.5),
        ("TestCutoff75Mesh", "MatCutoff75", 0.75),
    ] {
        let mut opaque = scene.clone();
        for m in &mut opaque.materials {
            if m.name == material {
                m.maps.alpha_mode = AlphaMode::Opaque;
            }
        }
        let share = pixels_of(&scene, mesh) / pixels_of(&opaque, mesh);
        let expected = texel_share(cutoff);
        assert!(
            (share - expected).abs() < 0.05,
            "{mesh}: {share} of its pixels kept, {expected} of its texels reach {cutoff}"
        );
    }
    let blend = pixels_of(&scene, "TestBlendMesh");
    let mut opaque = scene.clone();
    for m in &mut opaque.materials {
        m.maps.alpha_mode = AlphaMode::Opaque;
    }
    assert_eq!(blend, pixels_of(&opaque, "TestBlendMesh"));
}

#[test]
fn normal_tangent_test_bumps_lean_alike_in_both_columns() {
    // Each pair of tiles maps one normal map through differently laid out texture
    // coordinates (generated tangents here): both bumps rise toward the top of the
    // tile, so the upper half of each sphere's normals leans up (+y), and a flipped
    // bitangent would turn the right one down. The first pair's spheres are at these
    // pixels of a 1024 × 1024 render of the file's framing camera.
    let path = std::path::Path::new("tests/data/NormalTangentTest/NormalTangentTest.gltf");
    let scene = Scene::load(path).unwrap();
    let normals = sample_aov(&scene, 1024, Aov::Normal);
    for (name, cx, cy) in [("left", 187, 227), ("right", 292, 230)] {
        let mut lean = 0.0;
        let mut count = 0.0;
        for y in cy - 30..cy - 8 {
            for x in cx - 20..cx + 20 {
                lean += normals.pixel(x, y).y;
                count += 1.0;
            }
        }
        let lean = lean / count;
        assert!(
            lean > 0.1,
            "{name} sphere: the upper half's mean normal y is {lean}"
        );
    }
}

#[test]
fn texture_transform_test_shows_only_its_correct_tiles() {
    // The top row's three tiles show "correct" images (green, blue and cyan with a
    // tick) only where the offset is applied; without it, yellow "not supported"
    // images. Yellow shows on the bottom row only in small markers.
    let path = std::path::Path::new("tests/data/TextureTransformTest/TextureTransformTest.gltf");
    let scene = Scene::load(path).unwrap();
    let albedo = sample_aov(&scene, 256, Aov::Albedo);
    let is = |p: &Vec3, f: fn(Vec3) -> bool| f(*p);
    let yellow = |c: Vec3| c.x > 0.4 && c.y > 0.4 && c.z < 0.1;
    let tick_green = |c: Vec3| c.y > 0.4 && c.x < 0.1 && c.z < 0.1;
    let share = |f: fn(Vec3) -> bool| {
        albedo.pixels.iter().filter(|p| is(p, f)).count() as f32 / albedo.pixels.len() as f32
    };
    assert!(share(yellow) < 0.01, "yellow: {}", share(yellow));
    assert!(share(tick_green) > 0.02, "green: {}", share(tick_green));
}
