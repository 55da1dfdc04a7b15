//! Output files: the format follows the extension, EXR and HDR keep unclamped linear
//! values, 16-bit PNGs have 16-bit levels, `--json` is the only thing on stdout, `default`
//! names the built-in scene, and a failed render leaves the previous file alone.

use std::path::PathBuf;

/// The folder these tests render into.
fn dir() -> PathBuf {
    crate::common::scratch_dir("outputs")
}

/// A 4 × 4 image of a plane with emission 2.5 (over-bright) and nothing else.
fn bright_scene() -> PathBuf {
    let path = dir().join("bright.toml");
    std::fs::write(
        &path,
        r#"
        [camera]
        eye = [0.0, 1.0, 0.0]
        target = [0.0, 0.0, 0.0]
        up = [0.0, 0.0, -1.0]
        width = 4
        height = 4
        [render]
        global_ambient = [0.0, 0.0, 0.0]
        [[material]]
        name = "glow"
        ambient = [0.0, 0.0, 0.0]
        diffuse = [0.0, 0.0, 0.0]
        emission = [2.5, 0.25, 0.0]
        [[plane]]
        normal = [0.0, 1.0, 0.0]
        material = "glow"
        "#,
    )
    .unwrap();
    path
}

/// Runs `specula <args>` in [`dir`].
fn specula(args: &[&str]) -> std::process::Output {
    crate::common::specula_in(&dir(), args)
}

#[test]
fn exr_and_hdr_keep_the_linear_values() {
    let scene = bright_scene();
    let scene = scene.to_str().unwrap();
    for name in ["bright.exr", "bright.hdr"] {
        let out = specula(&["render", scene, "--backend", "cpu", "-o", name]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let (w, h, values) = specula::image_io::read_rgb_f32(&dir().join(name)).unwrap();
        assert_eq!((w, h), (4, 4));
        // RGBE keeps about 8 bits of mantissa; EXR is exact.
        let tolerance = if name.ends_with("exr") { 1e-6 } else { 0.02 };
        assert!(
            (values[0] - 2.5).abs() < tolerance * 2.5,
            "{name}: {values:?}"
        );
        assert!((values[1] - 0.25).abs() < tolerance, "{name}: {values:?}");
    }
    // The PNG clamps: 255 and round(0.25 × 255) = 64.
    let out = specula(&["render", scene, "--backend", "cpu", "-o", "bright.png"]);
    assert!(out.status.success());
    let (_, _, rgb) = specula::image_io::read_png_rgb8(&dir().join("bright.png")).unwrap();
    assert_eq!(&rgb[..3], &[255, 64, 0]);
}

#[test]
fn hdr_writes_values_too_small_for_rgbe_as_black_not_as_huge_ones() {
    // RGBE's one shared exponent bottoms out near 2^-128; a specular term raised to a
    // high power on a terminator gives such values, which once wrapped to about 1e31.
    let path = dir().join("tiny.hdr");
    let pixels = vec![
        glam::Vec3::new(1e-39, 1e-40, 0.0),
        glam::Vec3::new(3e-38, 0.0, 1e-45),
        glam::Vec3::new(1.0, 0.5, 0.25),
        glam::Vec3::splat(1e-6),
    ];
    let image = specula::Image {
        width: 2,
        height: 2,
        pixels,
    };
    specula::image_io::write_image(&path, &image, false, specula::image_io::OutputFormat::Hdr)
        .unwrap();
    let (_, _, values) = specula::image_io::read_rgb_f32(&path).unwrap();
    for (i, v) in values.chunks_exact(3).enumerate() {
        let expected = image.pixels[i];
        for c in 0..3 {
            assert!(
                (v[c] - expected[c]).abs() <= 0.01 * expected.max_element() + 1e-30,
                "pixel {i}: {v:?}, expected {expected:?}"
            );
        }
    }
}

#[test]
fn sixteen_bit_png_levels() {
    let scene = bright_scene();
    let out = specula(&[
        "render",
        scene.to_str().unwrap(),
        "--backend",
        "cpu",
        "--bit-depth",
        "16",
        "-o",
        "bright16.png",
    ]);
    assert!(out.status.success());
    let image = image::open(dir().join("bright16.png")).unwrap().to_rgb16();
    // round(0.25 × 65535) = 16384.
    assert_eq!(image.get_pixel(0, 0).0, [65535, 16384, 0]);
    let out = specula(&["render", "--bit-depth", "12", "-o", "x.png"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("8 or 16 bits"));
}

#[test]
fn json_is_the_only_thing_on_stdout() {
    let out = specula(&[
        "render",
        "--backend",
        "cpu",
        "--width",
        "32",
        "--height",
        "24",
        "--json",
        "-o",
        "j.png",
    ]);
    assert!(out.status.success());
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(summary["width"], 32);
    assert_eq!(summary["height"], 24);
    assert_eq!(summary["camera_rays"], 32 * 24);
    assert_eq!(summary["outputs"][0], "j.png");
    assert!(
        !out.stderr.is_empty(),
        "the summary line still goes to stderr"
    );
}

#[test]
fn default_names_the_built_in_scene() {
    let small = ["--backend", "cpu", "--width", "24", "--height", "16"];
    let omitted = specula(&[&["render", "-o", "omitted.png"][..], &small].concat());
    assert!(omitted.status.success(), "{omitted:?}");
    let named = specula(&[&["render", "default", "-o", "named.png"][..], &small].concat());
    assert!(named.status.success(), "{named:?}");
    let read = |name: &str| image::open(dir().join(name)).unwrap().to_rgba8();
    assert_eq!(read("omitted.png"), read("named.png"));
    let info = specula(&["info", "default"]);
    assert!(info.status.success(), "{info:?}");
    assert!(String::from_utf8_lossy(&info.stdout).contains("710 triangles"));
}

#[test]
fn a_failed_render_leaves_the_previous_file_alone() {
    // A folder of its own: the other tests' renders write temporary files as they go.
    let dir = dir().join("failed");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("keep.png"), b"previous").unwrap();
    let out = crate::common::specula_in(&dir, &["render", "missing.toml", "-o", "keep.png"]);
    assert!(!out.status.success());
    assert_eq!(std::fs::read(dir.join("keep.png")).unwrap(), b"previous");
    let out = crate::common::specula_in(&dir, &["render", "-o", "picture.jpg"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown image format"));
    // No temporary files are left behind.
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty());
}

#[test]
fn max_memory_refuses_before_allocating() {
    // 960 × 540 pixels at 36 bytes each is 18 MiB, over a 1 MiB cap.
    let out = specula(&["render", "--max-memory", "1M", "-o", "capped.png"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        stderr.contains("more than --max-memory 1.0 MiB"),
        "{stderr}"
    );
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    assert!(!dir().join("capped.png").exists());
    let out = specula(&[
        "render",
        "--backend",
        "cpu",
        "--max-memory",
        "1G",
        "-o",
        "roomy.png",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = specula(&["render", "--max-memory", "lots", "-o", "x.png"]);
    assert!(!out.status.success());
}

#[test]
fn the_cli_writes_each_aov_beside_the_image() {
    let dir = crate::common::scratch_dir("aov");
    let out = crate::common::specula_in(
        &dir,
        &[
            "render",
            "--backend",
            "cpu",
            "--width",
            "32",
            "--height",
            "18",
            "--aov",
            "depth,normal,albedo,primitive,shadow",
            "-o",
            "frame.png",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for aov in ["depth", "normal", "albedo", "primitive", "shadow"] {
        let (w, h, _) =
            specula::image_io::read_rgb_f32(&dir.join(format!("frame.{aov}.exr"))).unwrap();
        assert_eq!((w, h), (32, 18), "{aov:?}");
    }
}
