//! What the fuzz targets (fuzz/, `cargo +nightly fuzz run toml_scene|gltf_scene`) check,
//! on inputs kept here: the loaders return a scene or an error, never panic, and what they
//! accept prepares and renders. No fuzzing run has found a crash yet; inputs that once
//! were dangerous are listed below, and any crash the fuzzers find joins them.

use std::path::Path;

use specula::{RenderOptions, Scene, prepare};

fn render_if_accepted(scene: Result<Scene, specula::Error>) -> Result<(), String> {
    let scene = scene.map_err(|e| e.to_string())?;
    let options = RenderOptions {
        width: Some(4),
        height: Some(3),
        ..RenderOptions::default()
    };
    let prepared = prepare(&scene, &options).map_err(|e| e.to_string())?;
    let _ = crate::common::cpu_render(&prepared, &|_| {});
    Ok(())
}

#[test]
fn toml_inputs() {
    let cases: &[(&str, Option<&str>)] = &[
        // A sphere of 2^31 vertices would take all the memory before failing.
        (
            "[[mesh]]\nuv_sphere = { slices = 65535, stacks = 65535 }",
            Some("more than 16777216"),
        ),
        ("[camera]\nwidth = 4294967295\nheight = 4294967295", None),
        ("[[light]]\nposition = [0, 0, 0, 1e-45]", None),
        (
            "[[sphere]]\ncenter = [1e38, 1e38, 1e38]\nradius = 1e38",
            None,
        ),
        ("[[plane]]\nnormal = [1e-30, 0, 0]", None),
        (
            "[[mesh]]\npositions = [[0,0,0],[1e38,0,0],[0,1e38,0]]",
            None,
        ),
        (
            "[[polygon]]\nvertices = [[0,0,0],[1,0,0],[1,1,0],[0,1,0],[0.5,0.5,0]]",
            None,
        ),
        (
            "[[area_light]]\nshape = \"sphere\"\ncenter = [0,0,0]\nradius = 1e-30",
            None,
        ),
        (
            "[render]\nmax_depth = 16\n[[material]]\nname = \"m\"\nreflectivity = [1,1,1]\n[[sphere]]\ncenter = [0,0,0]\nradius = 1\nmaterial = \"m\"",
            None,
        ),
        ("\u{feff}[camera]", None),
        ("[[mesh]]\nfile = \"/dev/null.gltf\"", Some("dev/null.gltf")),
    ];
    for (text, error) in cases {
        let result = render_if_accepted(specula::scene::toml::parse(
            text,
            Path::new("case.toml"),
            Path::new("."),
        ));
        if let Some(expected) = error {
            let message = result.expect_err(text);
            assert!(message.contains(expected), "{text}: {message}");
        }
    }
    // The committed seeds (a fuzzing run adds its own files beside them; those only have
    // to load or fail, without panicking).
    for entry in std::fs::read_dir("fuzz/corpus/toml_scene").unwrap() {
        let path = entry.unwrap().path();
        let Ok(text) = std::fs::read_to_string(&path) else {
            continue;
        };
        let result = render_if_accepted(specula::scene::toml::parse(&text, &path, Path::new(".")));
        if path.extension().is_some_and(|e| e == "toml") {
            result.unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        }
    }
}

#[test]
fn gltf_inputs() {
    let dir = crate::common::scratch_dir("fuzz-regressions");
    let cases: &[(&str, &[u8])] = &[
        ("empty.gltf", b""),
        ("truncated.glb", b"glTF\x02\x00\x00\x00\xff\xff\xff\xff"),
        ("no_scenes.gltf", br#"{"asset":{"version":"2.0"}}"#),
        (
            "bad_accessor.gltf",
            br#"{"asset":{"version":"2.0"},"buffers":[{"byteLength":4,"uri":"data:application/octet-stream;base64,AAAAAA=="}],
               "bufferViews":[{"buffer":0,"byteLength":4}],
               "accessors":[{"bufferView":0,"componentType":5126,"count":1000,"type":"VEC3"}],
               "meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}]}"#,
        ),
        (
            "cycle.gltf",
            br#"{"asset":{"version":"2.0"},"nodes":[{"children":[1]},{"children":[0]}],"scenes":[{"nodes":[0]}]}"#,
        ),
    ];
    for (name, bytes) in cases {
        let path = dir.join(name);
        std::fs::write(&path, bytes).unwrap();
        let _ = render_if_accepted(Scene::load(&path));
    }
    for entry in std::fs::read_dir("fuzz/corpus/gltf_scene").unwrap() {
        let path = entry.unwrap().path();
        let copy = dir.join(path.file_name().unwrap());
        std::fs::copy(&path, &copy).unwrap();
        // The corpus files reference buffers they do not carry: an error, not a panic.
        let _ = render_if_accepted(Scene::load(&copy));
    }
}
