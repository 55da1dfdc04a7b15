//! What the fuzz targets (fuzz/, `cargo +nightly fuzz run TARGET`) check, on inputs kept
//! here: the loaders return a scene or an error, never panic, and what they accept prepares
//! and renders. Inputs that once were dangerous are listed below, and any crash the
//! fuzzers find joins them.
//!
//! The structure-aware targets (`gltf_structure`, `merge_record`, `render_options`) decode
//! their bytes with `arbitrary` into edits, PNG pieces and render options; their decoding
//! and what they do with it live in fuzz/common/, included here, so that every file of
//! their corpus folders is replayed exactly as the target runs it.

use std::path::Path;

use specula::{RenderOptions, Scene, prepare};

#[path = "../../fuzz/common/gltf_structure.rs"]
mod gltf_structure;
#[path = "../../fuzz/common/merge_record.rs"]
mod merge_record;
#[path = "../../fuzz/common/render_options.rs"]
mod render_options;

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
        let bytes = std::fs::read(&path).unwrap();
        // Named as the target names its input: `.glb` by the magic, `.gltf` otherwise.
        let extension = if bytes.starts_with(b"glTF") {
            "glb"
        } else {
            "gltf"
        };
        let stem = path.file_stem().unwrap().to_string_lossy();
        let copy = dir.join(format!("{stem}.{extension}"));
        std::fs::write(&copy, bytes).unwrap();
        // The corpus files reference buffers they do not carry: an error, not a panic.
        let _ = render_if_accepted(Scene::load(&copy));
    }
}

/// Runs every file of fuzz/corpus/`target` through the target's `run`, each to the end:
/// the test fails, naming every file that panicked, where one did. The seeds named in
/// `accepted` must also get through (load and render, merge, prepare): a seed that no
/// longer does has stopped testing what it was made for.
fn replay(
    target: &str,
    run: fn(&[u8]) -> Result<(), String>,
    describe: fn(&[u8]) -> String,
    accepted: &[&str],
) {
    let dir = Path::new("fuzz/corpus").join(target);
    let mut names = Vec::new();
    let mut failures = Vec::new();
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let data = std::fs::read(&path).unwrap();
        // Shown when the test fails: what the bytes stand for.
        eprintln!("{target}: replaying {name}: {}", describe(&data));
        match std::panic::catch_unwind(|| run(&data)) {
            Err(_) => failures.push(format!("{name} panicked")),
            Ok(Err(e)) if accepted.contains(&name.as_str()) => {
                failures.push(format!("{name} did not get through: {e}"))
            }
            Ok(_) => {}
        }
        names.push(name);
    }
    for seed in accepted {
        if !names.iter().any(|n| n == seed) {
            failures.push(format!("{seed} is missing"));
        }
    }
    assert!(failures.is_empty(), "{}: {failures:#?}", dir.display());
}

#[test]
fn gltf_structure_corpus() {
    replay(
        "gltf_structure",
        gltf_structure::run,
        |data| match gltf_structure::Input::decode(data) {
            Some(input) => format!("{input:?}\n{}", input.edited().0),
            None => "no input".into(),
        },
        &[
            "seed-triangle",
            "seed-lit-triangle",
            "seed-lit-triangle-glb",
            "seed-box",
            "seed-box-glb",
            "seed-second-primitive",
        ],
    );
}

#[test]
fn merge_record_corpus() {
    replay(
        "merge_record",
        merge_record::run,
        |data| format!("{:?}", merge_record::Input::decode(data)),
        &["seed-one-rgb8-piece", "seed-two-rgb16-pieces"],
    );
}

#[test]
fn render_options_corpus() {
    replay(
        "render_options",
        render_options::run,
        |data| format!("{:?}", render_options::Input::decode(data)),
        &[
            "seed-default",
            "seed-default-32x24-spp4",
            "seed-tiny-tile-1-of-3",
            "seed-tiny-crop-depth-16",
        ],
    );
}
