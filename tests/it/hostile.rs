//! Hostile and careless input, as an attacker or a careless user would give it: every
//! case must exit non-zero (never with a panic's 101 or a signal) within 5 seconds, with
//! one line on stderr naming the file and what is wrong, and must not echo bytes read
//! from a file it should not have read.
//!
//! The glTF cases are one edit each to a valid one-triangle file, so that the edit alone
//! is what the loader must catch.

use std::path::Path;
use std::process::ExitStatus;

use serde_json::{Value, json};

use crate::common::{TempDir, run_limited, specula_command};

/// A text that only the files outside the scene hold: a case that prints it has read
/// one of them and shown its bytes.
const SECRET: &str = "secret-7f3a";

/// Runs `specula <args>` in `dir` under the common run limit: its status and stderr.
fn run(dir: &Path, args: &[&str]) -> (ExitStatus, String) {
    let mut command = specula_command();
    command.args(args);
    run_limited(dir, command)
}

/// `specula render SCENE --backend B -o out.png` in `dir` must fail as the module says,
/// on both backends, with a message holding every one of `expected`.
fn assert_refused(dir: &Path, scene: &str, extra: &[&str], expected: &[&str]) {
    for backend in ["cpu", "gpu"] {
        let mut args = vec![
            "render",
            scene,
            "--backend",
            backend,
            "--width",
            "8",
            "--height",
            "8",
            "-o",
            "out.png",
        ];
        args.extend_from_slice(extra);
        let what = format!("specula {}", args.join(" "));
        let (status, stderr) = run(dir, &args);
        use std::os::unix::process::ExitStatusExt;
        assert!(
            status.signal().is_none(),
            "{what}: killed by a signal: {stderr}"
        );
        assert!(!status.success(), "{what}: exit 0, stderr {stderr:?}");
        assert_ne!(status.code(), Some(101), "{what}: panicked: {stderr}");
        let message = stderr.trim_end();
        assert_eq!(
            message.lines().count(),
            1,
            "{what}: not one line: {stderr:?}"
        );
        assert!(message.starts_with("error:"), "{what}: {message}");
        assert!(
            message.contains(scene),
            "{what}: {message:?} does not name {scene}"
        );
        for needle in expected {
            assert!(
                message.contains(needle),
                "{what}: {message:?} lacks {needle:?}"
            );
        }
        assert!(
            !message.contains(SECRET),
            "{what}: shows a file's bytes: {message}"
        );
        assert!(
            !dir.join("out.png").exists(),
            "{what}: wrote out.png despite the error"
        );
    }
}

/// A valid glTF document: one triangle, positions and indices in `tri.bin`.
fn triangle() -> Value {
    json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
             "min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 0.0]},
            {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}
        ],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 36},
            {"buffer": 0, "byteOffset": 36, "byteLength": 6}
        ],
        "buffers": [{"uri": "tri.bin", "byteLength": 44}]
    })
}

/// The bytes of `tri.bin`.
fn triangle_bin() -> Vec<u8> {
    let positions: [f32; 9] = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0];
    let indices: [u16; 4] = [0, 1, 2, 0];
    let mut bytes: Vec<u8> = positions.iter().flat_map(|p| p.to_le_bytes()).collect();
    bytes.extend(indices.iter().flat_map(|i| i.to_le_bytes()));
    bytes
}

/// A folder `scene/` holding `tri.bin` and the document `edit` makes of [`triangle`] as
/// `scene/t.gltf`, beside a file `secret.txt` that the scene must not read.
fn edited(name: &str, edit: impl FnOnce(&mut Value)) -> TempDir {
    let dir = TempDir::new(&format!("hostile-{name}"));
    dir.write("secret.txt", format!("{SECRET}\n").repeat(64));
    let scene = dir.path().join("scene");
    std::fs::create_dir(&scene).unwrap();
    std::fs::write(scene.join("tri.bin"), triangle_bin()).unwrap();
    let mut document = triangle();
    edit(&mut document);
    std::fs::write(scene.join("t.gltf"), document.to_string()).unwrap();
    dir
}

/// `d` with a material whose base colour is a texture of `image`, on its primitive.
fn with_image(d: &mut Value, image: Value) {
    d["meshes"][0]["primitives"][0]["material"] = json!(0);
    d["materials"] = json!([{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}]);
    d["textures"] = json!([{"source": 0}]);
    d["images"] = json!([image]);
}

fn scene_dir(dir: &TempDir) -> std::path::PathBuf {
    dir.path().join("scene")
}

#[test]
fn the_unedited_triangle_renders() {
    let dir = edited("valid", |_| {});
    let (status, stderr) = run(
        &scene_dir(&dir),
        &[
            "render",
            "t.gltf",
            "--backend",
            "cpu",
            "--width",
            "8",
            "--height",
            "8",
            "-o",
            "out.png",
        ],
    );
    assert!(status.success(), "{stderr}");
}

#[test]
fn resources_outside_the_scene_folder_are_refused() {
    for (i, uri) in [
        "../secret.txt",
        "%2e%2e/secret.txt",
        "./../scene/../secret.txt",
        "/etc/passwd",
        "link.bin",
    ]
    .into_iter()
    .enumerate()
    {
        let dir = edited(&format!("outside-{i}"), |d| {
            d["buffers"][0]["uri"] = json!(uri)
        });
        std::os::unix::fs::symlink(
            dir.path().join("secret.txt"),
            scene_dir(&dir).join("link.bin"),
        )
        .unwrap();
        assert_refused(
            &scene_dir(&dir),
            "t.gltf",
            &[],
            &["outside the scene's folder"],
        );
    }
    let dir = edited("outside-file-uri", |d| {
        d["buffers"][0]["uri"] = json!("file:///etc/passwd")
    });
    assert_refused(&scene_dir(&dir), "t.gltf", &[], &["buffer 0", "absolute"]);

    // An image a material uses, outside the folder.
    let dir = edited("outside-image", |d| {
        with_image(d, json!({"uri": "../secret.txt"}))
    });
    assert_refused(
        &scene_dir(&dir),
        "t.gltf",
        &[],
        &["outside the scene's folder"],
    );

    // TOML scenes: a texture and a mesh file.
    let dir = TempDir::new("hostile-toml-outside");
    dir.write("secret.txt", SECRET);
    std::fs::create_dir(dir.path().join("scene")).unwrap();
    let scene = dir.path().join("scene");
    std::fs::write(
        scene.join("texture.toml"),
        "[[material]]\nname = \"m\"\ntexture = \"../secret.txt\"\n",
    )
    .unwrap();
    std::fs::write(
        scene.join("mesh.toml"),
        "[[mesh]]\nfile = \"../../../../../../etc/passwd\"\n",
    )
    .unwrap();
    assert_refused(&scene, "texture.toml", &[], &["outside the scene's folder"]);
    assert_refused(&scene, "mesh.toml", &[], &["outside the scene's folder"]);
}

#[test]
fn allowed_folders_widen_what_a_scene_may_read() {
    let dir = edited("allowed", |d| {
        d["buffers"][0]["uri"] = json!("../shared/tri.bin")
    });
    std::fs::create_dir(dir.path().join("shared")).unwrap();
    std::fs::write(dir.path().join("shared/tri.bin"), triangle_bin()).unwrap();
    let args = [
        "render",
        "t.gltf",
        "--backend",
        "cpu",
        "--width",
        "8",
        "--height",
        "8",
    ];
    let (status, stderr) = run(&scene_dir(&dir), &args);
    assert!(!status.success() && stderr.contains("outside"), "{stderr}");
    let mut allowed = args.to_vec();
    allowed.extend(["--allow-path", "../shared", "-o", "out.png"]);
    let (status, stderr) = run(&scene_dir(&dir), &allowed);
    assert!(status.success(), "{stderr}");
}

#[test]
fn only_regular_files_are_read() {
    // A FIFO would block an open for reading until a writer came; a device never ends.
    let dir = edited("fifo", |d| d["buffers"][0]["uri"] = json!("fifo.bin"));
    let fifo = scene_dir(&dir).join("fifo.bin");
    assert!(
        std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    assert_refused(&scene_dir(&dir), "t.gltf", &[], &["not a regular file"]);

    let dir = edited("device", |d| d["buffers"][0]["uri"] = json!("zero.bin"));
    std::os::unix::fs::symlink("/dev/zero", scene_dir(&dir).join("zero.bin")).unwrap();
    assert_refused(
        &scene_dir(&dir),
        "t.gltf",
        &["--allow-path", "/dev"],
        &["not a regular file"],
    );

    // `diff` reads its images the same way.
    let (status, stderr) = run(&scene_dir(&dir), &["diff", "zero.bin", "zero.bin"]);
    assert!(
        !status.success() && stderr.contains("not a regular file"),
        "{stderr}"
    );

    let dir = TempDir::new("hostile-device-scene");
    std::os::unix::fs::symlink("/dev/urandom", dir.path().join("s.gltf")).unwrap();
    std::os::unix::fs::symlink("/dev/zero", dir.path().join("zero.png")).unwrap();
    dir.write(
        "zero.toml",
        "[[material]]\nname = \"m\"\ntexture = \"zero.png\"\n",
    );
    assert_refused(dir.path(), "s.gltf", &[], &["not a regular file"]);
    assert_refused(
        dir.path(),
        "zero.toml",
        &["--allow-path", "/dev"],
        &["not a regular file"],
    );
}

/// Each edit breaks one rule of the glTF 2.0 specification.
#[test]
fn malformed_gltf_is_refused_before_it_is_read() {
    type Edit = fn(&mut Value);
    let cases: &[(&str, Edit, &str)] = &[
        (
            "count-0",
            |d| d["accessors"][0]["count"] = json!(0),
            "accessor 0",
        ),
        (
            "count-2^62",
            |d| d["accessors"][0]["count"] = json!(1u64 << 62),
            "accessor 0",
        ),
        (
            "count-max",
            |d| d["accessors"][0]["count"] = json!(u64::MAX),
            "accessor 0",
        ),
        (
            "accessor-offset-max",
            |d| d["accessors"][0]["byteOffset"] = json!(u64::MAX),
            "accessor 0",
        ),
        (
            "view-offset-max",
            |d| d["bufferViews"][0]["byteOffset"] = json!(u64::MAX),
            "bufferView 0",
        ),
        (
            "view-past-buffer",
            |d| d["bufferViews"][1]["byteLength"] = json!(4000),
            "bufferView 1",
        ),
        (
            "float-indices",
            |d| d["accessors"][1]["componentType"] = json!(5126),
            "accessor 1",
        ),
        (
            "short-indices",
            |d| d["accessors"][1]["componentType"] = json!(5122),
            "indices",
        ),
        (
            "vec3-indices",
            |d| d["accessors"][1]["type"] = json!("VEC3"),
            "accessor 1",
        ),
        (
            "byte-texcoord",
            |d| {
                d["accessors"].as_array_mut().unwrap().push(json!(
                    {"bufferView": 0, "componentType": 5120, "count": 3, "type": "VEC2"}
                ));
                d["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_0"] = json!(2);
            },
            "TEXCOORD_0",
        ),
        (
            "no-such-accessor",
            |d| d["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(9),
            "accessor 9",
        ),
        (
            "stride-4",
            |d| d["bufferViews"][0]["byteStride"] = json!(4),
            "byteStride",
        ),
        (
            "stride-7",
            |d| d["bufferViews"][0]["byteStride"] = json!(7),
            "byteStride",
        ),
        (
            "bad-escape",
            |d| d["buffers"][0]["uri"] = json!("a%ff.bin"),
            "buffer 0",
        ),
        (
            "vec2-positions",
            |d| d["accessors"][0]["type"] = json!("VEC2"),
            "POSITION",
        ),
        (
            "byte-positions",
            |d| {
                d["accessors"][0]["componentType"] = json!(5121);
                d["accessors"][0]["normalized"] = json!(true);
            },
            "POSITION",
        ),
        (
            "own-child",
            |d| d["nodes"][0]["children"] = json!([0]),
            "node 0",
        ),
        (
            "two-cycle",
            |d| {
                d["nodes"] = json!([{"mesh": 0}, {"children": [2]}, {"children": [1]}]);
            },
            "ancestor",
        ),
        (
            "three-cycle",
            |d| {
                d["nodes"] = json!([{"mesh": 0}, {"children": [2]}, {"children": [3]},
                                    {"children": [1]}]);
            },
            "ancestor",
        ),
        (
            "two-parents",
            |d| {
                d["nodes"] = json!([{"mesh": 0}, {"children": [0]}, {"children": [0]}]);
                d["scenes"][0]["nodes"] = json!([1, 2]);
            },
            "node 0",
        ),
        (
            "version-3",
            |d| d["asset"]["version"] = json!("3.0"),
            "asset.version",
        ),
        (
            "required-extension",
            |d| d["extensionsRequired"] = json!(["KHR_draco_mesh_compression"]),
            "KHR_draco_mesh_compression",
        ),
        (
            "buffer-short",
            |d| d["buffers"][0]["byteLength"] = json!(4000),
            "byteLength",
        ),
        (
            "image-without-source",
            |d| {
                with_image(d, json!({"name": "nothing"}));
            },
            "image 0",
        ),
        (
            "image-view-without-mime-type",
            |d| {
                with_image(d, json!({"bufferView": 0}));
            },
            "mimeType",
        ),
        (
            "camera-znear",
            |d| {
                d["cameras"] = json!([{"type": "perspective",
                                       "perspective": {"yfov": 0.8, "znear": -1.0}}]);
                d["nodes"][0]["camera"] = json!(0);
            },
            "camera 0",
        ),
    ];
    for (name, edit, expected) in cases {
        let dir = edited(name, edit);
        assert_refused(&scene_dir(&dir), "t.gltf", &[], &[expected]);
    }
}

#[test]
fn lights_outside_the_extensions_ranges_are_refused() {
    let spot = |inner: f64, outer: f64, intensity: f64| {
        move |d: &mut Value| {
            d["extensionsUsed"] = json!(["KHR_lights_punctual"]);
            d["extensions"] = json!({"KHR_lights_punctual": {"lights": [
                {"type": "spot", "intensity": intensity,
                 "spot": {"innerConeAngle": inner, "outerConeAngle": outer}}]}});
            d["nodes"][0]["extensions"] = json!({"KHR_lights_punctual": {"light": 0}});
        }
    };
    for (i, (inner, outer, intensity)) in [(0.6, 0.5, 1.0), (0.1, 1.7, 1.0), (0.1, 0.5, -1.0)]
        .into_iter()
        .enumerate()
    {
        let dir = edited(&format!("light-{i}"), spot(inner, outer, intensity));
        assert_refused(&scene_dir(&dir), "t.gltf", &[], &["light 0"]);
    }
    let dir = edited("light-valid", spot(0.1, 0.5, 1.0));
    let (status, stderr) = run(
        &scene_dir(&dir),
        &[
            "render",
            "t.gltf",
            "--backend",
            "cpu",
            "--width",
            "8",
            "--height",
            "8",
            "-o",
            "out.png",
        ],
    );
    assert!(status.success(), "{stderr}");
}

/// `specula <args>` in `dir` under `ulimit -v kib`, as [`run`] runs it.
fn run_with_address_space(dir: &Path, kib: u64, args: &[&str]) -> (ExitStatus, String) {
    let script = format!("ulimit -v {kib}; exec \"$0\" \"$@\"");
    let mut command = std::process::Command::new("sh");
    command
        .args(["-c", script.as_str(), env!("CARGO_BIN_EXE_specula")])
        .args(args);
    run_limited(dir, command)
}

/// A clean refusal: exit 1 (neither a panic's 101 nor a signal), one line holding
/// every one of `expected`.
fn assert_one_line_error(what: &str, status: ExitStatus, stderr: &str, expected: &[&str]) {
    use std::os::unix::process::ExitStatusExt;
    assert!(
        status.signal().is_none(),
        "{what}: killed by a signal: {stderr}"
    );
    assert_eq!(status.code(), Some(1), "{what}: {stderr}");
    let message = stderr.trim_end();
    assert_eq!(
        message.lines().count(),
        1,
        "{what}: not one line: {stderr:?}"
    );
    for needle in expected {
        assert!(
            message.contains(needle),
            "{what}: {message:?} lacks {needle:?}"
        );
    }
}

#[test]
fn what_does_not_fit_in_memory_is_refused_before_it_is_made() {
    let dir = TempDir::new("hostile-memory");
    // An image that declares 11000 x 11000 texels in a file of a few hundred bytes.
    let mut png = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut png, 11000, 11000);
        encoder.set_color(png::ColorType::Rgb);
        let mut writer = encoder.write_header().unwrap();
        let mut stream = writer.stream_writer().unwrap();
        let row = vec![0u8; 3 * 11000];
        use std::io::Write;
        for _ in 0..11000 {
            stream.write_all(&row).unwrap();
        }
        stream.finish().unwrap();
    }
    dir.write("big.png", &png);
    dir.write(
        "big.toml",
        "[[material]]\nname = \"m\"\ntexture = \"big.png\"\n\
         [[mesh]]\nmaterial = \"m\"\npositions = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]\n",
    );
    assert_refused(
        dir.path(),
        "big.toml",
        &["--max-memory", "100M"],
        &["11000x11000", "100.0 MiB"],
    );
    dir.write(
        "sphere.toml",
        "[[mesh]]\nuv_sphere = { slices = 4095, stacks = 4095 }\n",
    );
    assert_refused(
        dir.path(),
        "sphere.toml",
        &["--max-memory", "1G"],
        &["uv_sphere", "1.0 GiB"],
    );

    // The address-space limit counts as much as --max-memory does.
    let args = [
        "render",
        "--backend",
        "cpu",
        "--width",
        "16384",
        "--height",
        "16384",
        "-o",
        "o.png",
    ];
    let (status, stderr) = run_with_address_space(dir.path(), 2_000_000, &args);
    assert_one_line_error(
        "16384x16384 under ulimit -v",
        status,
        &stderr,
        &["16384x16384", "available"],
    );
    assert!(!dir.path().join("o.png").exists());
}

#[test]
fn the_gpu_backend_refuses_an_address_space_its_driver_cannot_start_in() {
    let dir = TempDir::new("hostile-address-space");
    let args = [
        "render",
        "--backend",
        "gpu",
        "--width",
        "8",
        "--height",
        "8",
        "-o",
        "o.png",
    ];
    let (status, stderr) = run_with_address_space(dir.path(), 800_000, &args);
    assert_one_line_error(
        "gpu under ulimit -v 800000",
        status,
        &stderr,
        &["address space"],
    );
}

#[test]
fn copies_the_builders_cannot_separate_render_as_one_copy() {
    // Three hundred copies of one triangle in one place: the tree builders chain them
    // deeper than traversal allows. Oracle: they draw exactly what one copy draws.
    let copy = "[[mesh]]\npositions = [[-1, -1, 0], [1, -1, 0], [0, 1, 0]]\n";
    let lights = "[[light]]\nposition = [0, 0, 4, 1]\n";
    let one = crate::common::toml_scene(&format!("{lights}{copy}"));
    let many = crate::common::toml_scene(&format!("{lights}{}", copy.repeat(300)));
    let options = specula::RenderOptions {
        width: Some(32),
        height: Some(24),
        ..Default::default()
    };
    for backend in [specula::Backend::Cpu, specula::Backend::Gpu] {
        let Ok(mut engine) = specula::Engine::new(backend, &Default::default()) else {
            assert!(
                std::env::var_os("CI").is_none(),
                "no Vulkan device under CI"
            );
            continue;
        };
        let mut render = |scene: &specula::Scene| {
            let prepared = engine.prepare(scene, &options).expect("prepare");
            engine.render(&prepared, &|_| {}).expect("render").0
        };
        let (a, b) = (render(&one), render(&many));
        assert!(
            a.pixels.iter().any(|p| p.max_element() > 0.0),
            "{backend:?}: black"
        );
        assert_eq!(a, b, "{backend:?}");
    }
}

#[test]
fn errors_name_the_scene_show_sizes_in_their_units_and_do_not_echo_whole_inputs() {
    let dir = TempDir::new("hostile-messages");
    // Lit, so that no warning precedes the error.
    dir.write(
        "huge.toml",
        "[camera]\nwidth = 200000\nheight = 200000\n[[light]]\nposition = [0.0, 0.0, 1.0, 0.0]\n",
    );
    let (status, stderr) = run(dir.path(), &["render", "huge.toml", "--backend", "cpu"]);
    assert_one_line_error(
        "a huge size",
        status,
        &stderr,
        &["huge.toml", "200000x200000"],
    );
    dir.write("small.toml", "");
    assert_refused(
        dir.path(),
        "small.toml",
        &["--max-memory", "1K"],
        &["1.0 KiB"],
    );
    // A ten-megabyte key is named, not echoed whole.
    dir.write("key.toml", format!("{} = 1\n", "k".repeat(10 << 20)));
    let (status, stderr) = run(dir.path(), &["render", "key.toml", "-o", "out.png"]);
    assert_one_line_error(
        "a huge unknown key",
        status,
        &stderr,
        &["key.toml", "unknown"],
    );
    assert!(stderr.len() < 2000, "{} bytes of message", stderr.len());
}
