//! The OBJ (with MTL) and PLY loaders against what the files say and docs/obj-ply.md
//! maps them to: a cube and its TOML twin, which writes the same triangles and the
//! mapped materials inline, render the same image; every MTL key and `illum` model
//! lands on the material fields the mapping gives; a PLY quad reads the same in text
//! and in binary, its 8-bit colours decoded from sRGB; bad files are refused in one
//! line naming them, never with a panic; and the files an OBJ names outside its folder
//! are not read.

use std::collections::HashSet;
use std::path::Path;

use glam::{Vec2, Vec3, Vec4};
use specula::scene::{LoadOptions, Material, Mesh, Scene, TextureRef};
use specula::{Error, RenderOptions};

use crate::common::{TempDir, load_scene, toml_scene};

/// What only files outside a scene's folder hold: a message that shows it has read one.
const SECRET: &str = "secret-7f3a";

/// Three vertices and the triangle they make.
const TRIANGLE: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";

fn assert_close(what: &str, actual: Vec3, expected: Vec3) {
    assert!(
        (actual - expected).abs().max_element() <= 1e-6,
        "{what}: got {actual:?}, expected {expected:?}"
    );
}

/// Every field of `actual` as `expected` gives it (numbers within 1e-6).
fn assert_material(actual: &Material, expected: &Material) {
    let name = &expected.name;
    assert_eq!(actual.name, *name);
    for (field, a, e) in [
        ("ambient", actual.ambient, expected.ambient),
        ("diffuse", actual.diffuse, expected.diffuse),
        ("specular", actual.specular, expected.specular),
        ("emission", actual.emission, expected.emission),
        ("reflectivity", actual.reflectivity, expected.reflectivity),
        ("transparency", actual.transparency, expected.transparency),
    ] {
        assert_close(&format!("{name}: {field}"), a, e);
    }
    for (field, a, e) in [
        ("shininess", actual.shininess, expected.shininess),
        ("ior", actual.ior, expected.ior),
    ] {
        assert!((a - e).abs() <= 1e-6, "{name}: {field} {a}, expected {e}");
    }
    assert_eq!(actual.fresnel, expected.fresnel, "{name}: fresnel");
    assert_eq!(actual.maps, expected.maps, "{name}: maps");
}

/// The geometry of two meshes, which must be equal to the bit.
fn assert_same_geometry(what: &str, actual: &Mesh, expected: &Mesh) {
    assert_eq!(actual.positions, expected.positions, "{what}: positions");
    assert_eq!(actual.normals, expected.normals, "{what}: normals");
    assert_eq!(actual.uvs, expected.uvs, "{what}: uvs");
    assert_eq!(actual.colors, expected.colors, "{what}: colours");
    assert_eq!(actual.indices, expected.indices, "{what}: indices");
    assert_eq!(actual.material, expected.material, "{what}: material");
}

/// The CPU backend's render of `scene` at its own size, as the 8-bit image it writes.
fn render_rgb8(scene: &Scene) -> Vec<u8> {
    let prepared = specula::prepare(scene, &RenderOptions::default()).unwrap();
    let (image, _) = crate::common::cpu_render(&prepared, &|_| {});
    image.to_rgb8(scene.render.srgb)
}

/// `Scene::load` of `file` in `dir`, which must fail with one line that names the file
/// and holds every one of `expected`; the message.
fn assert_refused(dir: &Path, file: &str, expected: &[&str]) -> String {
    let message = match Scene::load(&dir.join(file)) {
        Ok(_) => panic!("{file}: loaded"),
        Err(e) => e.to_string(),
    };
    assert_eq!(message.lines().count(), 1, "{file}: {message:?}");
    assert!(message.contains(file), "{message:?} does not name {file}");
    for needle in expected {
        assert!(
            message.contains(needle),
            "{file}: {message:?} lacks {needle:?}"
        );
    }
    message
}

// ---------------------------------------------------------------------------------------
// OBJ and MTL.

#[test]
fn the_obj_cube_renders_as_its_toml_twin() {
    let obj = load_scene("tests/data/obj/scene.toml");
    let twin = load_scene("tests/data/obj/twin.toml");
    assert!(obj.warnings.is_empty(), "{:?}", obj.warnings);
    assert_eq!(obj.meshes.len(), 2);
    assert_eq!(twin.meshes.len(), 2);
    for (i, (a, b)) in obj.meshes.iter().zip(&twin.meshes).enumerate() {
        assert_same_geometry(&format!("mesh {i}"), a, b);
    }
    assert_eq!(obj.materials.len(), twin.materials.len());
    for (a, b) in obj.materials.iter().zip(&twin.materials) {
        assert_material(a, b);
    }

    let (a, b) = (render_rgb8(&obj), render_rgb8(&twin));
    assert_eq!(a.len(), 64 * 48 * 3);
    assert_eq!(a.len(), b.len());
    // The same image: every channel of every pixel within 1/255 (one 8-bit level).
    let worst = a
        .iter()
        .zip(&b)
        .map(|(x, y)| x.abs_diff(*y))
        .max()
        .unwrap_or(0);
    assert!(
        worst <= 1,
        "the OBJ scene and its twin differ by {worst}/255"
    );
    // And not two blank images: two materials, a floor and a shadow make many colours.
    let colours: HashSet<&[u8]> = a.chunks_exact(3).collect();
    assert!(colours.len() >= 16, "only {} colours", colours.len());
}

#[test]
fn the_cube_loads_as_a_scene_with_its_materials_mapped() {
    let scene = load_scene("tests/data/obj/cube.obj");
    assert!(scene.warnings.is_empty(), "{:?}", scene.warnings);
    // A framing camera and a headlight, as a glTF without either gets.
    assert!(scene.render.srgb);
    assert_eq!(scene.lights.len(), 1);
    assert_eq!(scene.camera.target, Vec3::ZERO);

    let names: Vec<&str> = scene.materials.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(names, ["default", "red", "glow"]);
    // cube.mtl, by the table in docs/obj-ply.md.
    assert_material(
        &scene.materials[1],
        &Material {
            name: "red".into(),
            ambient: Vec3::new(0.2, 0.05, 0.05),
            diffuse: Vec3::new(0.8, 0.1, 0.1),
            specular: Vec3::splat(0.5),
            shininess: 128.0, // Ns 200, clamped
            ..Material::default()
        },
    );
    assert_material(
        &scene.materials[2],
        &Material {
            name: "glow".into(),
            ambient: Vec3::splat(0.2), // no Ka: OpenGL's default
            diffuse: Vec3::new(0.2, 0.3, 0.8),
            specular: Vec3::splat(0.3), // Ks 0.3: one number is grey
            emission: Vec3::new(0.1, 0.05, 0.0), // Ke
            reflectivity: Vec3::splat(0.3), // illum 7: Ks
            transparency: Vec3::splat(0.25), // 1 − d
            ior: 1.33,
            fresnel: true, // illum 7
            ..Material::default()
        },
    );

    let summary: Vec<(&str, u32, usize)> = scene
        .meshes
        .iter()
        .map(|m| (m.name.as_str(), m.material, m.indices.len()))
        .collect();
    assert_eq!(summary, [("cube", 1, 6), ("cube", 2, 6)]);
    let front = &scene.meshes[0];
    assert_eq!(front.normals[..4], [Vec3::Z; 4]);
    // OBJ's vt 0 0 is the image's bottom-left corner; ours has v = 0 at the top.
    assert_eq!(
        front.uvs[..4],
        [
            Vec2::new(0.0, 1.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(0.0, 0.0)
        ]
    );
    assert!(front.colors.is_empty());
}

/// A folder holding `m.obj`, one triangle whose `mtllib` is `m.mtl`, and `m.mtl`.
fn obj_with_library(name: &str, mtl: &str) -> TempDir {
    let dir = TempDir::new(name);
    dir.write("m.obj", format!("mtllib m.mtl\n{TRIANGLE}"));
    dir.write("m.mtl", mtl);
    dir
}

#[test]
fn every_illum_model_maps_as_documented() {
    let dir = obj_with_library(
        "obj-illum",
        "newmtl constant\nKd 0.4 0.5 0.6\nKs 1 1 1\nillum 0\n\
         newmtl matte\nKd 0.5 0.5 0.5\nKs 0.9 0.9 0.9\nNs 10\nillum 1\n\
         newmtl mirror\nKs 0.7 0.7 0.7\nillum 3\n\
         newmtl glass\nKs 0.1 0.1 0.1\nd 0.2\nNi 1.45\nillum 4\n\
         newmtl fresnel mirror\nKs 0.8\nillum 5\n\
         newmtl refracting\nKs 0.4\nd 0.5\nillum 6\n\
         newmtl fresnel glass\nKs 0.9\nTr 0.6\nNi 0\nillum 7\n\
         newmtl other\nillum 9\nNs 1000\nKe 0.5 0.25 0.125\n",
    );
    let scene = Scene::load(&dir.path().join("m.obj")).unwrap();
    let d = Material::default();
    let expected = [
        Material {
            name: "constant".into(),
            ambient: Vec3::ZERO,
            diffuse: Vec3::ZERO,
            specular: Vec3::ZERO,
            emission: Vec3::new(0.4, 0.5, 0.6),
            ..d.clone()
        },
        Material {
            name: "matte".into(),
            diffuse: Vec3::splat(0.5),
            specular: Vec3::ZERO,
            shininess: 10.0,
            ..d.clone()
        },
        Material {
            name: "mirror".into(),
            specular: Vec3::splat(0.7),
            reflectivity: Vec3::splat(0.7),
            ..d.clone()
        },
        Material {
            name: "glass".into(),
            specular: Vec3::splat(0.1),
            reflectivity: Vec3::splat(0.1),
            transparency: Vec3::splat(0.8),
            ior: 1.45,
            ..d.clone()
        },
        Material {
            name: "fresnel mirror".into(),
            specular: Vec3::splat(0.8),
            reflectivity: Vec3::splat(0.8),
            fresnel: true,
            ..d.clone()
        },
        Material {
            name: "refracting".into(),
            specular: Vec3::splat(0.4),
            reflectivity: Vec3::splat(0.4),
            transparency: Vec3::splat(0.5),
            ..d.clone()
        },
        // Tr is 1 − d; an ior that is not positive is the default, 1.5.
        Material {
            name: "fresnel glass".into(),
            specular: Vec3::splat(0.9),
            reflectivity: Vec3::splat(0.9),
            transparency: Vec3::splat(0.6),
            fresnel: true,
            ..d.clone()
        },
        // illum 9 is shaded as 2, with a warning; Ns 1000 is clamped to 128.
        Material {
            name: "other".into(),
            shininess: 128.0,
            emission: Vec3::new(0.5, 0.25, 0.125),
            ..d
        },
    ];
    assert_eq!(scene.materials.len(), 1 + expected.len());
    for (actual, expected) in scene.materials[1..].iter().zip(&expected) {
        assert_material(actual, expected);
    }
    assert_eq!(scene.warnings.len(), 1, "{:?}", scene.warnings);
    assert!(
        scene.warnings[0].contains("material \"other\": illum 9 is not supported"),
        "{:?}",
        scene.warnings
    );
}

#[test]
fn points_and_lines_are_not_drawn() {
    let dir = TempDir::new("obj-lines");
    dir.write(
        "lines.obj",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\np 1\nl 1 2\nl 1 2 4 3\nf 2 4 3\n",
    );
    let scene = Scene::load(&dir.path().join("lines.obj")).unwrap();
    assert!(scene.warnings.is_empty(), "{:?}", scene.warnings);
    assert_eq!(scene.triangle_count(), 1);
}

#[test]
fn a_missing_library_or_image_is_a_warning_and_an_image_there_a_texture() {
    let dir = TempDir::new("obj-textures");
    dir.write(
        "gone.obj",
        format!("mtllib gone.mtl\nusemtl red\n{TRIANGLE}"),
    );
    let scene = Scene::load(&dir.path().join("gone.obj")).unwrap();
    assert_eq!(scene.meshes[0].material, 0);
    assert_eq!(scene.warnings.len(), 1, "{:?}", scene.warnings);
    assert!(
        scene.warnings[0].contains("gone.obj")
            && scene.warnings[0]
                .contains("material library \"gone.mtl\" missing; using the default material"),
        "{:?}",
        scene.warnings
    );

    // A library that is there but lacks the material used says so too.
    dir.write("typo.mtl", "newmtl read\nKd 1 0 0\n");
    dir.write(
        "typo.obj",
        format!("mtllib typo.mtl\nusemtl red\n{TRIANGLE}"),
    );
    let scene = Scene::load(&dir.path().join("typo.obj")).unwrap();
    assert_eq!(scene.meshes[0].material, 0);
    assert!(
        scene.warnings.len() == 1 && scene.warnings[0].contains("(red)"),
        "{:?}",
        scene.warnings
    );

    let image = specula::Image {
        width: 2,
        height: 1,
        pixels: vec![Vec3::X, Vec3::Y],
    };
    specula::image_io::write_png(&dir.path().join("wood.png"), &image, true).unwrap();
    dir.write(
        "t.mtl",
        "newmtl wood\nmap_Kd wood.png\nnewmtl lost\nmap_Kd lost.png\nnewmtl again\nmap_Kd wood.png\n",
    );
    dir.write(
        "t.obj",
        "mtllib t.mtl\nusemtl wood\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n\
         f 1/1 2/2 3/3\n",
    );
    let scene = Scene::load(&dir.path().join("t.obj")).unwrap();
    assert_eq!(scene.textures.len(), 1, "wood.png is loaded once");
    assert_eq!((scene.textures[0].width, scene.textures[0].height), (2, 1));
    let maps: Vec<_> = scene.materials[1..]
        .iter()
        .map(|m| m.maps.base_color)
        .collect();
    assert_eq!(
        maps,
        [Some(TextureRef::new(0)), None, Some(TextureRef::new(0))]
    );
    assert_eq!(scene.warnings.len(), 1, "{:?}", scene.warnings);
    assert!(
        scene.warnings[0].contains("lost.png\" missing"),
        "{:?}",
        scene.warnings
    );
    assert_eq!(scene.meshes[0].material, 1);
    assert_eq!(
        scene.meshes[0].uvs,
        [
            Vec2::new(0.0, 1.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(0.0, 0.0)
        ]
    );
}

#[test]
fn bad_obj_and_mtl_files_are_refused_with_their_line() {
    let dir = TempDir::new("obj-bad");
    let vertices = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
    for (i, (face, expected)) in [
        (
            "f 1 2 4",
            "line 4: face refers to vertex 4, but the file has 3",
        ),
        (
            "f -1 -2 -9",
            "line 4: face refers to vertex -9, but only 3 precede it",
        ),
        // Far out of range: tobj would multiply the index unchecked.
        (
            "f 1//99999999999999999 2 3",
            "line 4: face refers to normal",
        ),
        ("f 1/x/ 2 3", "line 4: face corner \"1/x/\""),
    ]
    .into_iter()
    .enumerate()
    {
        let name = format!("face{i}.obj");
        std::fs::write(dir.path().join(&name), format!("{vertices}{face}\n")).unwrap();
        assert_refused(dir.path(), &name, &[expected]);
    }
    dir.write("vertex.obj", "v 0 0\n");
    assert_refused(
        dir.path(),
        "vertex.obj",
        &["line 1: a vertex has 2 numbers"],
    );
    dir.write("latin1.obj", b"# caf\xe9\n".as_slice());
    assert_refused(dir.path(), "latin1.obj", &["not UTF-8"]);
    // A colour of two numbers, which tobj's own parser would panic on.
    dir.write("two.mtl", "newmtl a\nKd 0.5 0.5\n");
    dir.write("two.obj", format!("mtllib two.mtl\n{TRIANGLE}"));
    assert_refused(
        dir.path(),
        "two.obj",
        &["material library \"two.mtl\": line 2: Kd needs one or three numbers"],
    );
    // A material whose numbers are not finite.
    dir.write("nan.mtl", "newmtl a\nKd NaN 0 0\n");
    dir.write("nan.obj", format!("mtllib nan.mtl\n{TRIANGLE}"));
    assert_refused(dir.path(), "nan.obj", &["material \"a\"", "non-finite"]);
}

#[test]
fn files_an_obj_names_outside_its_folder_are_not_read() {
    let dir = TempDir::new("obj-outside");
    dir.write("outside.mtl", format!("newmtl {SECRET}\nKd 1 0 0\n"));
    dir.write("outside.png", SECRET);
    let scene = dir.path().join("scene");
    std::fs::create_dir(&scene).unwrap();
    std::os::unix::fs::symlink(dir.path().join("outside.mtl"), scene.join("link.mtl")).unwrap();
    let write = |name: &str, text: String| std::fs::write(scene.join(name), text).unwrap();
    write("up.obj", format!("mtllib ../outside.mtl\n{TRIANGLE}"));
    write("link.obj", format!("mtllib link.mtl\n{TRIANGLE}"));
    write("image.mtl", "newmtl m\nmap_Kd ../outside.png\n".into());
    write("image.obj", format!("mtllib image.mtl\n{TRIANGLE}"));
    for obj in ["up.obj", "link.obj", "image.obj"] {
        let error = Scene::load(&scene.join(obj)).err().unwrap();
        let message = error.to_string();
        assert!(
            matches!(error, Error::OutsideScene { .. }),
            "{obj}: {message}"
        );
        assert!(
            message.contains(obj) && message.contains("outside the scene's folder"),
            "{obj}: {message}"
        );
        assert!(
            !message.contains(SECRET),
            "{obj}: shows the file's bytes: {message}"
        );
    }
    // A library that is not there, inside or out, is only missing.
    write("gone.obj", format!("mtllib ../gone.mtl\n{TRIANGLE}"));
    let loaded = Scene::load(&scene.join("gone.obj")).unwrap();
    assert!(
        loaded.warnings.len() == 1 && loaded.warnings[0].contains("\"../gone.mtl\" missing"),
        "{:?}",
        loaded.warnings
    );
    // The folders allowed widen what may be read.
    let options = LoadOptions {
        allowed_folders: vec![dir.path().to_path_buf()],
        ..LoadOptions::default()
    };
    let widened = Scene::load_with(&scene.join("up.obj"), &options).unwrap();
    assert_eq!(widened.materials[1].name, SECRET);
}

// ---------------------------------------------------------------------------------------
// PLY.

#[test]
fn a_ply_quad_reads_the_same_in_text_and_binary() {
    let ascii = load_scene("tests/data/ply/tri.ply");
    let binary = load_scene("tests/data/ply/tri-binary.ply");
    for (what, scene) in [("tri.ply", &ascii), ("tri-binary.ply", &binary)] {
        assert!(scene.warnings.is_empty(), "{what}: {:?}", scene.warnings);
        assert_eq!(scene.meshes.len(), 1, "{what}");
        let mesh = &scene.meshes[0];
        assert_eq!(mesh.material, 0, "{what}");
        assert_eq!(
            mesh.positions,
            [Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y],
            "{what}"
        );
        // The quad, fanned from its first corner.
        assert_eq!(mesh.indices, [[0, 1, 2], [0, 2, 3]], "{what}");
        // As given, normalised: (0, 0, 2) and (0, 3, 4) are not of unit length.
        let normals = [Vec3::Z, Vec3::Z, Vec3::new(0.0, 0.6, 0.8), Vec3::Z];
        for (i, (&n, e)) in mesh.normals.iter().zip(normals).enumerate() {
            assert_close(&format!("{what}: normal {i}"), n, e);
        }
        // v points up in the file and down in our textures.
        assert_eq!(
            mesh.uvs,
            [
                Vec2::new(0.0, 1.0),
                Vec2::new(1.0, 1.0),
                Vec2::new(1.0, 0.0),
                Vec2::new(0.0, 0.0)
            ],
            "{what}"
        );
        // uchar colours are sRGB: 128 is 0.2158605 in linear (IEC 61966-2-1); alpha 51
        // is 0.2, not decoded.
        let grey = 0.215_860_5;
        let colours = [
            Vec4::new(1.0, 0.0, 0.0, 1.0),
            Vec4::new(0.0, 1.0, 0.0, 1.0),
            Vec4::new(0.0, 0.0, 1.0, 1.0),
            Vec4::new(grey, grey, grey, 0.2),
        ];
        assert_eq!(mesh.colors.len(), 4, "{what}");
        for (i, (&c, e)) in mesh.colors.iter().zip(colours).enumerate() {
            assert!(
                (c - e).abs().max_element() <= 1e-6,
                "{what}: colour {i} {c:?}, expected {e:?}"
            );
        }
    }
    assert_same_geometry("binary against ascii", &binary.meshes[0], &ascii.meshes[0]);
    assert_eq!(ascii.meshes[0].name, "tri");
}

#[test]
fn a_ply_is_a_toml_mesh_too() {
    let scene = toml_scene("[[mesh]]\nfile = \"ply/tri.ply\"\ntranslate = [0.0, 0.0, 1.0]\n");
    assert_eq!(scene.triangle_count(), 2);
    assert_eq!(scene.meshes[0].positions[0], Vec3::Z);
    assert_eq!(scene.meshes[0].colors.len(), 4);
}

#[test]
fn bad_ply_files_are_refused_in_one_line_naming_them() {
    let dir = TempDir::new("ply-bad");
    let header = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
                  property float z\nelement face 1\nproperty list uchar int vertex_indices\n\
                  end_header\n";
    let vertices = "0 0 0\n1 0 0\n0 1 0\n";
    dir.write("range.ply", format!("{header}{vertices}3 0 1 5\n"));
    assert_refused(
        dir.path(),
        "range.ply",
        &["face 0 has vertex index 5, out of range for 3 vertices"],
    );
    dir.write("negative.ply", format!("{header}{vertices}3 0 -1 2\n"));
    assert_refused(
        dir.path(),
        "negative.ply",
        &["face 0 has a negative vertex index"],
    );
    dir.write(
        "word.ply",
        format!("{header}0 zero 0\n1 0 0\n0 1 0\n3 0 1 2\n"),
    );
    assert_refused(dir.path(), "word.ply", &["line 10:"]);

    // Cut short, a file is refused: either its header declares more than is left, or
    // the parser runs out of bytes.
    dir.write("short.ply", format!("{header}{vertices}"));
    let binary = std::fs::read("tests/data/ply/tri-binary.ply").unwrap();
    let mut cut_files = vec!["short.ply".to_string()];
    for cut in [1, 10, 17, 40, 100] {
        let name = format!("cut{cut}.ply");
        dir.write(&name, &binary[..binary.len() - cut]);
        cut_files.push(name);
    }
    for name in &cut_files {
        let message = assert_refused(dir.path(), name, &[]);
        assert!(
            message.contains("end of file") || message.contains("truncated"),
            "{name}: {message}"
        );
    }

    for (name, text) in [
        ("stl.ply", "solid cube\nfacet normal 0 0 1\n"),
        ("empty.ply", ""),
        ("plywood.ply", "plywood\n"),
    ] {
        dir.write(name, text);
        assert_refused(dir.path(), name, &["is not a PLY file"]);
    }
    dir.write(
        "faces.ply",
        "ply\nformat ascii 1.0\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n",
    );
    assert_refused(dir.path(), "faces.ply", &["has no vertex element"]);
    dir.write(
        "flat.ply",
        "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n0 0\n",
    );
    assert_refused(dir.path(), "flat.ply", &["no number z"]);
}

/// Every prefix of the sample files, as a file cut short in a download would be: each
/// loads or is refused in one line, and none panics.
#[test]
fn every_prefix_of_the_samples_loads_or_is_refused_in_one_line() {
    let dir = TempDir::new("obj-ply-prefixes");
    dir.write(
        "cube.mtl",
        std::fs::read("tests/data/obj/cube.mtl").unwrap(),
    );
    for (sample, name) in [
        ("tests/data/obj/cube.obj", "cut.obj"),
        ("tests/data/ply/tri.ply", "cut.ply"),
        ("tests/data/ply/tri-binary.ply", "cut-binary.ply"),
    ] {
        let bytes = std::fs::read(sample).unwrap();
        for length in 0..bytes.len() {
            dir.write(name, &bytes[..length]);
            if let Err(e) = Scene::load(&dir.path().join(name)) {
                let message = e.to_string();
                assert!(
                    message.lines().count() == 1 && message.contains(name),
                    "{sample} cut to {length} bytes: {message:?}"
                );
            }
        }
    }
}
