//! The command line as a user meets it: clap's help and suggestions kept whole, shell
//! completions and the man page, options that cannot apply refused, the summary line's
//! times, `--json` on stdout in every subcommand, and `bench` from an empty folder.

use std::process::Output;

use crate::common::{TempDir, specula_in};

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fn run(args: &[&str]) -> Output {
    specula_in(std::path::Path::new("."), args)
}

/// The JSON object or array that is all of a run's stdout.
fn json_stdout(output: &Output) -> serde_json::Value {
    serde_json::from_slice(&output.stdout).unwrap_or_else(|e| {
        panic!(
            "stdout is not one JSON value ({e}): {}\nstderr: {}",
            text(&output.stdout),
            text(&output.stderr)
        )
    })
}

#[test]
fn usage_errors_keep_clap_s_help_suggestions_and_values() {
    // Alone: the whole help, exit 2.
    let alone = run(&[]);
    assert_eq!(alone.status.code(), Some(2));
    let help = text(&alone.stderr) + &text(&alone.stdout);
    for word in ["Usage:", "render", "bench", "completions", "man"] {
        assert!(help.contains(word), "no {word:?} in: {help}");
    }
    for (args, expected) in [
        (&["rendr"][..], "a similar subcommand exists: 'render'"),
        (
            &["render", "--widht", "3"],
            "a similar argument exists: '--width'",
        ),
        (
            &["render", "--shading", "smooth"],
            "[possible values: flat, gouraud, phong]",
        ),
        (&["diff"], "Usage: specula diff"),
    ] {
        let output = run(args);
        let stderr = text(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(expected), "{args:?}: {stderr}");
    }
}

#[test]
fn completions_and_the_man_page_name_every_subcommand() {
    for shell in ["bash", "zsh", "fish", "powershell", "elvish"] {
        let output = run(&["completions", shell]);
        assert!(output.status.success(), "{shell}: {}", text(&output.stderr));
        let script = text(&output.stdout);
        for word in ["render", "merge", "max-depth"] {
            assert!(script.contains(word), "{shell} completions lack {word}");
        }
    }
    let man = run(&["man"]);
    assert!(man.status.success());
    let page = text(&man.stdout);
    assert!(page.contains(".TH specula 1"), "{page}");
    for word in ["render", "bench", "diff"] {
        assert!(page.contains(word), "the man page lacks {word}");
    }
}

#[test]
fn options_that_cannot_apply_are_refused() {
    let dir = TempDir::new("cli-refused");
    for (args, expected) in [
        (
            &["render", "-o", "x.exr", "--bit-depth", "16"][..],
            "--bit-depth 16 is for PNG outputs",
        ),
        (
            &["render", "-o", "x.exr", "--bit-depth", "8"],
            "--bit-depth 8 is for PNG",
        ),
        (
            &["render", "-o", "x.hdr", "--srgb"],
            "--srgb chooses a PNG's encoding",
        ),
        (
            &["render", "-o", "x.exr", "--linear"],
            "--linear chooses a PNG's",
        ),
        (
            &["render", "-o", "x.png", "--backend", "cpu", "--device", "0"],
            "--device picks a Vulkan device; --backend cpu uses none",
        ),
    ] {
        let output = specula_in(dir.path(), args);
        let stderr = text(&output.stderr);
        assert!(!output.status.success(), "{args:?} was accepted");
        assert!(stderr.contains(expected), "{args:?}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{args:?}: {stderr}");
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            0,
            "{args:?} wrote a file"
        );
    }
}

#[test]
fn the_summary_gives_each_stage_s_time_and_a_tile_s_own_size() {
    let dir = TempDir::new("cli-summary");
    let common = ["--width", "64", "--height", "48", "--backend", "cpu"];
    let whole = specula_in(
        dir.path(),
        &[&["render", "-o", "w.png"][..], &common].concat(),
    );
    let line = text(&whole.stderr);
    assert!(whole.status.success(), "{line}");
    assert!(line.starts_with("w.png: 64x48, 1 spp, cpu"), "{line}");
    for stage in ["load ", "build ", "render ", "write ", "total "] {
        assert!(line.contains(stage), "no {stage:?} in {line}");
    }
    let tile = specula_in(
        dir.path(),
        &[
            &["render", "-o", "t.png", "--tile", "1/4", "--json"][..],
            &common,
        ]
        .concat(),
    );
    let line = text(&tile.stderr);
    assert!(
        line.starts_with("t.png: 64x12 at (0, 12) of 64x48,"),
        "{line}"
    );
    let summary = json_stdout(&tile);
    assert_eq!(summary["crop"], serde_json::json!([0, 12, 64, 24]));
    let times: Vec<f64> = ["load", "build", "render", "write"]
        .iter()
        .map(|stage| summary[format!("{stage}_seconds")].as_f64().unwrap())
        .collect();
    let total = summary["total_seconds"].as_f64().unwrap();
    assert!(times.iter().all(|&t| t >= 0.0));
    assert!(times.iter().sum::<f64>() <= total + 1e-6, "{summary}");
}

#[test]
fn json_is_the_only_thing_on_stdout_in_every_subcommand() {
    let dir = TempDir::new("cli-json");
    let data = std::fs::canonicalize("tests/data").unwrap();
    let cameras = data.join("Cameras/Cameras.gltf");
    let info = specula_in(dir.path(), &["info", cameras.to_str().unwrap(), "--json"]);
    let info = json_stdout(&info);
    // Cameras.gltf: one perspective and one orthographic camera; the first is rendered.
    assert_eq!(info["cameras"].as_array().unwrap().len(), 2);
    assert_eq!(info["camera_index"], 0);
    assert_eq!(info["cameras"][1]["camera"]["projection"], "orthographic");
    let spots = data.join("Lights/LightsSpot.gltf");
    let info = json_stdout(&specula_in(
        dir.path(),
        &["info", spots.to_str().unwrap(), "--json"],
    ));
    let kinds: Vec<&str> = info["lights"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| l["type"].as_str().unwrap())
        .collect();
    assert_eq!(kinds, ["glTF spot"; 3]);

    let default = json_stdout(&specula_in(dir.path(), &["info", "default", "--json"]));
    let names: Vec<&str> = default["materials"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["name"].as_str().unwrap())
        .collect();
    assert!(
        names.contains(&"glass") && names.contains(&"mirror"),
        "{names:?}"
    );

    let size = ["--width", "32", "--height", "24", "--backend", "cpu"];
    for (name, shading) in [("a.png", "phong"), ("b.png", "flat")] {
        let out = specula_in(
            dir.path(),
            &[&["render", "-o", name, "--shading", shading][..], &size].concat(),
        );
        assert!(out.status.success(), "{}", text(&out.stderr));
    }
    let same = specula_in(dir.path(), &["diff", "a.png", "a.png", "--json"]);
    assert_eq!(same.status.code(), Some(0));
    let same = json_stdout(&same);
    assert_eq!(same["max_difference"], 0.0);
    assert_eq!(same["psnr_db"], serde_json::Value::Null);
    let differ = specula_in(dir.path(), &["diff", "a.png", "b.png", "--json"]);
    assert_eq!(differ.status.code(), Some(1));
    assert_eq!(json_stdout(&differ)["within_allowance"], false);
}

#[test]
fn bench_from_an_empty_folder_measures_the_embedded_scenes() {
    let dir = TempDir::new("cli-bench-anywhere");
    let output = specula_in(
        dir.path(),
        &[
            "bench",
            "--backend",
            "cpu",
            "--workload",
            "primary",
            "--width",
            "16",
            "--height",
            "12",
            "--runs",
            "1",
            "--warmup",
            "0",
            "--json",
        ],
    );
    assert!(output.status.success(), "{}", text(&output.stderr));
    let report = json_stdout(&output);
    let scenes: Vec<&str> = report["rows"]
        .as_array()
        .unwrap()
        .iter()
        .map(|row| row["scene"].as_str().unwrap())
        .collect();
    assert_eq!(
        scenes,
        [
            "default",
            "tests/data/Box/Box.gltf",
            "tests/data/Duck/Duck.gltf",
            "tests/data/Lights/LightsSpot.gltf",
            "tests/data/FlightHelmet/FlightHelmet.gltf",
            "tests/data/MetalRoughSpheresNoTextures/MetalRoughSpheresNoTextures.gltf",
        ]
    );
    // The triangle counts tests/data/README.md gives: the embedded models are the
    // committed ones.
    let triangles = report["rows"][5]["triangles"].as_u64().unwrap();
    assert_eq!(triangles, 1_040_213);
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn a_montage_puts_each_variant_beside_the_others_as_rendered_alone() {
    let dir = TempDir::new("cli-montage");
    let size = ["--width", "40", "--height", "30", "--backend", "cpu"];
    let run_in = |args: &[&str]| {
        let output = specula_in(dir.path(), &[args, &size].concat());
        assert!(
            output.status.success(),
            "{args:?}: {}",
            text(&output.stderr)
        );
    };
    run_in(&["render", "-o", "m.png", "--shading", "flat,gouraud,phong"]);
    run_in(&["render", "-o", "g.png", "--shading", "gouraud"]);
    let read = |name: &str| specula::image_io::read_rgb_f32(&dir.path().join(name)).unwrap();
    let (mw, mh, montage) = read("m.png");
    let (gw, gh, alone) = read("g.png");
    // Three 40-pixel panels and two 4-pixel gaps.
    assert_eq!((mw, mh, gw, gh), (128, 30, 40, 30));
    let at = |pixels: &[f32], width: u32, x: u32, y: u32| {
        let i = 3 * (y * width + x) as usize;
        [pixels[i], pixels[i + 1], pixels[i + 2]]
    };
    // Below the label (an 8-pixel glyph with a 2-pixel margin: 12 rows), the middle
    // panel is the Gouraud render itself.
    for y in 12..30 {
        for x in 0..40 {
            assert_eq!(
                at(&montage, mw, 44 + x, y),
                at(&alone, gw, x, y),
                "({x}, {y})"
            );
        }
        assert_eq!(
            at(&montage, mw, 41, y),
            [128.0 / 255.0; 3],
            "the gap at row {y}"
        );
    }
    let refused = specula_in(
        dir.path(),
        &[
            "render",
            "-o",
            "x.png",
            "--shading",
            "flat,phong",
            "--spp",
            "1,4",
        ],
    );
    assert!(text(&refused.stderr).contains("only one of --shading, --spp and --max-depth"));
}

#[test]
fn png_previews_of_the_outputs_map_their_values_to_visible_colours() {
    let dir = TempDir::new("cli-previews");
    let args = [
        "render",
        "-o",
        "out.png",
        "--width",
        "48",
        "--height",
        "27",
        "--backend",
        "cpu",
        "--aov",
        "normal,depth",
    ];
    for format in ["exr", "png"] {
        let output = specula_in(dir.path(), &[&args[..], &["--aov-format", format]].concat());
        assert!(output.status.success(), "{}", text(&output.stderr));
    }
    let read = |name: &str| specula::image_io::read_rgb_f32(&dir.path().join(name)).unwrap();
    let (_, _, values) = read("out.normal.exr");
    let (_, _, preview) = read("out.normal.png");
    let (_, _, depth) = read("out.depth.png");
    let mut hits = 0;
    for ((n, p), d) in values
        .chunks_exact(3)
        .zip(preview.chunks_exact(3))
        .zip(depth.chunks_exact(3))
    {
        if n == [0.0; 3] {
            assert_eq!(p, [0.0; 3], "a miss is black");
            assert_eq!(d, [0.0; 3], "a miss is black in the depth preview too");
        } else {
            hits += 1;
            for c in 0..3 {
                // 0.5·n + 0.5, written linear to 8 bits.
                assert!(
                    (p[c] - (0.5 * n[c] + 0.5)).abs() <= 0.5 / 255.0 + 1e-6,
                    "{n:?} {p:?}"
                );
            }
            assert!(d[0] >= 0.2 - 1e-6 && d[0] <= 1.0, "depth preview {d:?}");
        }
    }
    assert!(hits > 100, "{hits} hits");
}
