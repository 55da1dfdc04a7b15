//! Bad input through the `specula` binary: a clear one-line message and a non-zero exit,
//! never a panic and never an output file.
//!
//! Each case writes its scene into a fresh folder under the system temp dir and runs
//! `specula render` there. Every accepted case renders at most 16×12 pixels and every
//! rejected one fails before rendering, so each run is short by construction.

use std::path::Path;

use crate::common::TempDir;

const OUTPUT: &str = "out.png";

/// Runs `specula render <args> -o out.png` and checks the failure: non-zero exit, one
/// line on stderr that starts with "error:" and contains every one of `expected`, no
/// panic, no output file.
fn assert_fails(dir: &TempDir, args: &[&str], expected: &[&str]) {
    let mut full = vec!["render"];
    full.extend_from_slice(args);
    full.extend_from_slice(&["-o", OUTPUT]);
    let output = crate::common::specula_in(dir.path(), &full);
    let stderr = String::from_utf8_lossy(&output.stderr);
    let what = format!("specula {}", full.join(" "));
    assert!(
        !output.status.success(),
        "{what}: exit 0, stderr {stderr:?}"
    );
    assert!(!stderr.contains("panicked"), "{what}: {stderr}");
    let message = stderr.trim_end();
    assert_eq!(
        message.lines().count(),
        1,
        "{what}: not one line: {stderr:?}"
    );
    assert!(message.starts_with("error:"), "{what}: {message}");
    for needle in expected {
        assert!(
            message.contains(needle),
            "{what}: {message:?} lacks {needle:?}"
        );
    }
    // Each part of the message once: a cause printed twice reads as two errors.
    let parts: Vec<&str> = message.split(": ").collect();
    for (i, part) in parts.iter().enumerate() {
        assert!(
            !parts[i + 1..].contains(part),
            "{what}: {part:?} twice in {message:?}"
        );
    }
    assert!(
        !dir.path().join(OUTPUT).exists(),
        "{what}: wrote {OUTPUT} despite the error"
    );
}

/// Runs `specula render <args> -o out.png` and expects success and an image.
fn assert_renders(dir: &TempDir, args: &[&str]) -> (u32, u32, Vec<u8>) {
    let mut full = vec!["render"];
    full.extend_from_slice(args);
    full.extend_from_slice(&["-o", OUTPUT]);
    let output = crate::common::specula_in(dir.path(), &full);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        output.status.success(),
        "specula {}: {stderr}",
        full.join(" ")
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
    specula::image_io::read_png_rgb8(&dir.path().join(OUTPUT)).expect("read the PNG")
}

/// A minimal valid scene with `extra` appended.
fn scene_with(extra: &str) -> String {
    format!(
        r#"
[camera]
eye = [0.0, 0.0, 5.0]
width = 16
height = 12

[[sphere]]
center = [0.0, 0.0, 0.0]
radius = 1.0

[[light]]
{extra}
"#
    )
}

// ---------------------------------------------------------------------------------------
// Files that cannot be read or parsed.

#[test]
fn missing_file() {
    let dir = TempDir::new("missing");
    assert_fails(&dir, &["missing.toml"], &["missing.toml", "No such file"]);
    assert_fails(&dir, &["missing.gltf"], &["missing.gltf", "No such file"]);
}

#[test]
fn unknown_extension() {
    let dir = TempDir::new("extension");
    dir.write("scene.stl", "v 0 0 0\n");
    assert_fails(&dir, &["scene.stl"], &["scene.stl", "unknown scene format"]);
}

#[test]
fn malformed_toml() {
    let dir = TempDir::new("malformed-toml");
    dir.write("bad.toml", "[camera]\neye = [0.0, 0.0\n");
    assert_fails(&dir, &["bad.toml"], &["bad.toml", "line 2"]);
}

#[test]
fn malformed_gltf() {
    let dir = TempDir::new("malformed-gltf");
    dir.write("bad.gltf", b"{ \"asset\": not json \x00\xff");
    assert_fails(&dir, &["bad.gltf"], &["bad.gltf", "malformed glTF"]);
    // A binary glTF header followed by garbage.
    dir.write(
        "bad.glb",
        b"glTF\x02\x00\x00\x00\x10\x00\x00\x00garbage bytes",
    );
    assert_fails(&dir, &["bad.glb"], &["bad.glb", "malformed glTF"]);
    // Valid JSON that is not a glTF document, and a buffer that is not there.
    dir.write("empty.gltf", "{}");
    assert_fails(&dir, &["empty.gltf"], &["empty.gltf", "malformed glTF"]);
    dir.write(
        "nobuffer.gltf",
        r#"{"asset": {"version": "2.0"}, "buffers": [{"uri": "gone.bin", "byteLength": 12}]}"#,
    );
    assert_fails(&dir, &["nobuffer.gltf"], &["nobuffer.gltf", "buffer"]);
}

#[test]
fn unknown_key_names_key_and_line() {
    let dir = TempDir::new("unknown-key");
    dir.write(
        "unknown.toml",
        "[camera]\nfov_y_deg = 30.0\nfield_of_view = 30.0\n",
    );
    assert_fails(
        &dir,
        &["unknown.toml"],
        &["unknown.toml", "field_of_view", "line 3"],
    );
}

// ---------------------------------------------------------------------------------------
// Values out of range.

#[test]
fn negative_shininess() {
    let dir = TempDir::new("shininess");
    dir.write(
        "shiny.toml",
        "[[material]]\nname = \"m\"\nshininess = -1.0\n",
    );
    assert_fails(
        &dir,
        &["shiny.toml"],
        &["shiny.toml", "shininess -1", "negative"],
    );
}

#[test]
fn spot_cutoff_outside_0_to_90_and_not_180() {
    let dir = TempDir::new("cutoff");
    for cutoff in ["95.0", "-1.0", "90.5", "180.5"] {
        dir.write(
            "spot.toml",
            scene_with(&format!(
                "position = [0.0, 3.0, 0.0, 1.0]\nspot_cutoff = {cutoff}"
            )),
        );
        let value = cutoff.trim_end_matches(".0");
        assert_fails(
            &dir,
            &["spot.toml"],
            &[
                "spot.toml",
                "light 0",
                &format!("spot_cutoff {value} is outside"),
            ],
        );
    }
    // 180 (no cone) and the ends of [0, 90] are accepted.
    for cutoff in ["180.0", "90.0", "0.0"] {
        dir.write(
            "spot.toml",
            scene_with(&format!(
                "position = [0.0, 3.0, 0.0, 1.0]\nspot_cutoff = {cutoff}"
            )),
        );
        let (width, height, _) = assert_renders(&dir, &["spot.toml"]);
        assert_eq!((width, height), (16, 12));
        std::fs::remove_file(dir.path().join(OUTPUT)).expect("remove output");
    }
}

#[test]
fn zero_and_negative_sizes() {
    let dir = TempDir::new("size");
    dir.write("scene.toml", scene_with(""));
    assert_fails(
        &dir,
        &["scene.toml", "--width", "0"],
        &["image size 0x12", "at least 1"],
    );
    assert_fails(
        &dir,
        &["scene.toml", "--height", "0"],
        &["image size 16x0", "at least 1"],
    );
    dir.write("zero.toml", "[camera]\nwidth = 0\n");
    assert_fails(&dir, &["zero.toml"], &["zero.toml", "image size 0x600"]);
    dir.write("negative.toml", "[camera]\nheight = -4\n");
    assert_fails(&dir, &["negative.toml"], &["negative.toml", "line 2", "-4"]);
}

#[test]
fn negative_size_on_the_command_line() {
    // clap rejects these itself; its message spans several lines (usage and a tip), so
    // only its first line is held to the "error: ..." form.
    let dir = TempDir::new("size-cli");
    dir.write("scene.toml", scene_with(""));
    for (flag, value) in [("--width", "-1"), ("--height", "abc")] {
        let output = crate::common::specula_in(
            dir.path(),
            &["render", "scene.toml", flag, value, "-o", OUTPUT],
        );
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(!output.status.success(), "{stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
        let first = stderr.lines().next().unwrap_or("");
        assert!(
            first.starts_with("error:") && first.contains(value),
            "{first:?}"
        );
        assert!(!dir.path().join(OUTPUT).exists());
    }
}

#[test]
fn huge_size_fails_before_allocating() {
    let dir = TempDir::new("huge");
    dir.write("scene.toml", scene_with(""));
    assert_fails(
        &dir,
        &[
            "scene.toml",
            "--width",
            "4000000000",
            "--height",
            "4000000000",
        ],
        &["image size 4000000000x4000000000"],
    );
}

#[test]
fn non_finite_numbers() {
    let dir = TempDir::new("non-finite");
    for value in ["nan", "inf", "-inf"] {
        // With a camera, and without one (the framing camera must not take the blame).
        for camera in ["[camera]\neye = [0.0, 0.0, 5.0]\n", ""] {
            dir.write(
                "sphere.toml",
                format!("{camera}[[sphere]]\ncenter = [{value}, 0.0, 0.0]\nradius = 1.0\n"),
            );
            assert_fails(
                &dir,
                &["sphere.toml"],
                &["sphere.toml", "sphere 0", "non-finite"],
            );
        }
        dir.write(
            "mesh.toml",
            format!(
                "[[mesh]]\npositions = [[0.0, 0.0, 0.0], [1.0, {value}, 0.0], [0.0, 1.0, 0.0]]\n"
            ),
        );
        assert_fails(
            &dir,
            &["mesh.toml"],
            &["mesh.toml", "mesh 0", "position 1 is not finite"],
        );
    }
}

#[test]
fn index_out_of_range() {
    let dir = TempDir::new("index");
    dir.write(
        "mesh.toml",
        "[[mesh]]\npositions = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]\n\
         indices = [[0, 1, 2], [0, 1, 3]]\n",
    );
    assert_fails(
        &dir,
        &["mesh.toml"],
        &[
            "mesh.toml",
            "mesh 0",
            "triangle 1",
            "out of range for 3 vertices",
        ],
    );
}

#[test]
fn camera_up_parallel_to_view_direction() {
    let dir = TempDir::new("up");
    for up in ["[0.0, 0.0, 1.0]", "[0.0, 0.0, -3.0]", "[0.0, 0.0, 0.0]"] {
        dir.write(
            "camera.toml",
            format!("[camera]\neye = [0.0, 0.0, 5.0]\ntarget = [0.0, 0.0, 0.0]\nup = {up}\n"),
        );
        assert_fails(
            &dir,
            &["camera.toml"],
            &["camera.toml", "camera", "up is parallel"],
        );
    }
}

#[test]
fn unknown_material_name() {
    let dir = TempDir::new("material");
    dir.write(
        "material.toml",
        "[[material]]\nname = \"red\"\n\n[[sphere]]\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\nmaterial = \"blue\"\n",
    );
    assert_fails(
        &dir,
        &["material.toml"],
        &["material.toml", "sphere 0", "unknown material \"blue\""],
    );
}

// ---------------------------------------------------------------------------------------
// Odd but valid input.

#[test]
fn degenerate_triangles_are_skipped() {
    // Triangle 0 has three collinear corners (zero area); triangle 1 is fine.
    let text = r#"
[[mesh]]
positions = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
indices = [[0, 1, 2], [0, 1, 3]]
"#;
    let scene = specula::scene::toml::parse(text, Path::new("degenerate.toml"), Path::new("."))
        .expect("parses");
    assert_eq!(scene.triangle_count(), 1);
    assert_eq!(scene.meshes[0].indices, vec![[0, 1, 3]]);

    let dir = TempDir::new("degenerate");
    dir.write("degenerate.toml", format!("[[light]]\n{text}"));
    let (width, height, rgb) = assert_renders(
        &dir,
        &["degenerate.toml", "--width", "16", "--height", "12"],
    );
    assert_eq!((width, height), (16, 12));
    // The good triangle is in view: some pixels are not the black background.
    let lit = rgb.chunks_exact(3).filter(|p| p != &[0, 0, 0]).count();
    assert!(lit > 0, "only background");
}

#[test]
fn empty_scene_renders_the_background() {
    let dir = TempDir::new("empty");
    dir.write("empty.toml", "[render]\nbackground = [0.2, 0.4, 0.6]\n");
    let (width, height, rgb) =
        assert_renders(&dir, &["empty.toml", "--width", "16", "--height", "12"]);
    assert_eq!((width, height), (16, 12));
    // TOML scenes are written linear: round(255 × c).
    let background = [51u8, 102, 153];
    assert_eq!(rgb.len(), 16 * 12 * 3);
    for (i, pixel) in rgb.chunks_exact(3).enumerate() {
        assert_eq!(pixel, background, "pixel {i}");
    }
}

#[test]
fn toml_errors_name_the_line_and_the_nearest_material_name() {
    let parse = |text: &str| {
        specula::scene::toml::parse(text, Path::new("s.toml"), Path::new("."))
            .expect_err("refused")
            .to_string()
    };
    let materials = "[[material]]\nname = \"blue\"\n\n[[material]]\nname = \"red\"\n\n";
    let error = parse(&format!(
        "{materials}[[sphere]]\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\nmaterial = \"bleu\"\n"
    ));
    assert_eq!(
        error,
        "s.toml: line 10, column 12: sphere 0: unknown material \"bleu\" (did you mean \"blue\"?)"
    );
    let error = parse(&format!(
        "{materials}[[plane]]\nnormal = [0.0, 1.0, 0.0]\nmaterial = \"green\"\n"
    ));
    assert!(
        error.ends_with(
            "plane 0: unknown material \"green\" (the scene's materials: \"blue\", \"red\")"
        ),
        "{error}"
    );
    // Each table counts its own entries from 0, on the line the entry starts.
    let error = parse(
        "[[light]]\n\n[[area_light]]\nshape = \"sphere\"\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\nsamples = 0\n",
    );
    assert!(
        error.starts_with("s.toml: line 3: area_light 0: samples 0"),
        "{error}"
    );
    let error = parse("[[material]]\nname = \"a\"\nshininess = -1.0\n");
    assert_eq!(
        error,
        "s.toml: line 1: material 0 (\"a\"): shininess -1 is negative"
    );
    let error = parse("[[light]]\nposition = [1.0, 2.0, 3.0, inf]\n");
    assert!(
        error.contains("line 1: light 0: position [1, 2, 3, inf] must be finite"),
        "{error}"
    );
    // Values a directional light or an orthographic camera ignores are checked too.
    let error = parse("[[light]]\nposition = [1.0, 1.0, 1.0, 0.0]\nconstant_attenuation = -1.0\n");
    assert!(
        error.ends_with("light 0: attenuation factors must not be negative"),
        "{error}"
    );
    let error = parse("[camera]\nprojection = \"orthographic\"\nfov_y_deg = nan\n");
    assert!(
        error.contains("camera: fov_y_deg NaN must be between 0 and 180"),
        "{error}"
    );
    // serde's type names become the author's words.
    let error = parse("[camera]\nwidth = 800.5\n");
    assert!(
        error.ends_with("expected a whole number, 0 or more"),
        "{error}"
    );
    let error = parse("camera = 3\n");
    assert!(error.ends_with("expected a table"), "{error}");
}
