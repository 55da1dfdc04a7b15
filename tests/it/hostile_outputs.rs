//! Outputs under attack and interrupted: a symbolic link planted where the output or a
//! temporary file goes is replaced, never written through; SIGINT, SIGTERM, SIGKILL and
//! the file size limit leave no temporary file behind; an extension that does not name
//! what would be written is refused before any work; and `specula merge` checks every
//! field of a piece's record against the PNG before it trusts it.
//!
//! A refusal must exit non-zero (never with a panic's 101 or a signal) within 5 seconds,
//! with one line on stderr that starts with `error:` and names the file.

use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use serde_json::{Value, json};

use crate::common::{TempDir, specula_command};

/// A 4 × 4 view of one emissive plane: the fastest scene to render at any size.
const PLANE_SCENE: &str = r#"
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
emission = [0.5, 0.25, 0.0]
[[plane]]
normal = [0.0, 1.0, 0.0]
material = "glow"
"#;

/// Runs `command` in `dir` under the common run limit: its status and stderr.
fn run_in(dir: &Path, command: Command) -> (ExitStatus, String) {
    crate::common::run_limited(dir, command)
}

/// `specula <args>` in `dir`, as [`run_in`] runs it.
fn specula(dir: &Path, args: &[&str]) -> (ExitStatus, String) {
    let mut command = specula_command();
    command.args(args);
    run_in(dir, command)
}

/// The run failed as the module says, with a message holding each of `needles`.
fn assert_refused(what: &str, (status, stderr): &(ExitStatus, String), needles: &[&str]) {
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
    for needle in needles {
        assert!(
            message.contains(needle),
            "{what}: {message:?} lacks {needle:?}"
        );
    }
}

/// The names in `dir`, sorted.
fn names_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

#[test]
fn links_planted_at_the_temporary_name_and_the_output_are_not_followed() {
    let dir = TempDir::new("hostile-outputs-links");
    dir.write("plane.toml", PLANE_SCENE);
    dir.write("victim.txt", "victim");
    dir.write("victim2.txt", "victim2");
    // The name the temporary file used to have, `.NAME.PID.tmp`: the shell's PID is the
    // renderer's once it execs it.
    std::os::unix::fs::symlink("victim.txt", dir.path().join("o.png")).unwrap();
    let mut command = Command::new("sh");
    command.args([
        "-c",
        r#"ln -s victim2.txt ".o.png.$$.tmp" && exec "$0" render plane.toml --backend cpu -o o.png"#,
        env!("CARGO_BIN_EXE_specula"),
    ]);
    let (status, stderr) = run_in(dir.path(), command);
    assert!(status.success(), "{stderr}");
    assert_eq!(
        std::fs::read(dir.path().join("victim.txt")).unwrap(),
        b"victim"
    );
    assert_eq!(
        std::fs::read(dir.path().join("victim2.txt")).unwrap(),
        b"victim2"
    );
    let output = dir.path().join("o.png");
    assert!(
        std::fs::symlink_metadata(&output).unwrap().is_file(),
        "o.png is still a link"
    );
    let (w, h, _) = specula::image_io::read_png_rgb8(&output).unwrap();
    assert_eq!((w, h), (4, 4));
}

#[test]
fn a_leftover_temporary_file_is_removed_by_the_next_write_and_a_lookalike_link_is_not() {
    let dir = TempDir::new("hostile-outputs-leftover");
    dir.write("plane.toml", PLANE_SCENE);
    dir.write("victim.txt", "victim");
    // What a writer killed by SIGKILL leaves on a filesystem without O_TMPFILE.
    dir.write(".o.png.specula-Ab3dE9.tmp", "half a PNG");
    // A link of that pattern, and a regular file of a near pattern: neither is ours.
    std::os::unix::fs::symlink("victim.txt", dir.path().join(".o.png.specula-Zz9yX8.tmp")).unwrap();
    dir.write(".o.png.specula-Ab3dE.tmp", "not ours");
    let run = specula(
        dir.path(),
        &["render", "plane.toml", "--backend", "cpu", "-o", "o.png"],
    );
    assert!(run.0.success(), "{}", run.1);
    assert_eq!(
        names_in(dir.path()),
        [
            ".o.png.specula-Ab3dE.tmp",
            ".o.png.specula-Zz9yX8.tmp",
            "o.png",
            "plane.toml",
            "victim.txt"
        ]
    );
    assert_eq!(
        std::fs::read(dir.path().join("victim.txt")).unwrap(),
        b"victim"
    );
}

/// The process `child` has a file open inside `dir` (not `dir` itself): it is writing
/// its output. Polled every millisecond; fails if the child ends first.
fn wait_until_writing(child: &mut Child, dir: &Path) {
    let fds = PathBuf::from(format!("/proc/{}/fd", child.id()));
    let dir = dir.canonicalize().unwrap();
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            panic!("specula ended ({status}) before it was seen writing");
        }
        let writing = std::fs::read_dir(&fds).into_iter().flatten().any(|e| {
            e.ok()
                .and_then(|e| std::fs::read_link(e.path()).ok())
                .is_some_and(|target| target.starts_with(&dir) && target != dir)
        });
        if writing {
            return;
        }
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "specula was not seen writing"
        );
        std::thread::sleep(Duration::from_millis(1));
    }
}

/// Starts a render of a 2400 × 2400 EXR (about 25 MB, written and synced for a tenth
/// of a second or more) into a fresh folder, sends `signal` (a `kill -s` name) once the
/// render is seen writing its output, and returns the folder and the exit status. The
/// scene lies in a folder of its own, so that the only file the render opens in its
/// output folder is the output; the scene's folder is returned too.
fn signal_while_writing(name: &str, signal: &str) -> (TempDir, TempDir, ExitStatus) {
    let scene_dir = TempDir::new(&format!("hostile-outputs-{name}-scene"));
    scene_dir.write("plane.toml", PLANE_SCENE);
    let scene = scene_dir.path().join("plane.toml");
    let dir = TempDir::new(&format!("hostile-outputs-{name}"));
    let mut child = specula_command()
        .args(["render", scene.to_str().unwrap(), "--backend", "cpu"])
        .args(["--width", "2400", "--height", "2400", "-o", "big.exr"])
        .current_dir(dir.path())
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("run specula");
    wait_until_writing(&mut child, dir.path());
    let kill = Command::new("kill")
        .args(["-s", signal, &child.id().to_string()])
        .status()
        .expect("run kill");
    assert!(kill.success());
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if start.elapsed() > Duration::from_secs(30) {
            let _ = child.kill();
            panic!("specula still running 30 s after SIG{signal}");
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    (scene_dir, dir, status)
}

/// What the output folder may hold after an interrupted write: nothing, or the whole
/// output where the rename came before the signal.
fn assert_nothing_left_over(dir: &Path, what: &str) {
    let names: Vec<String> = names_in(dir)
        .into_iter()
        .filter(|n| n != "big.exr")
        .collect();
    assert!(names.is_empty(), "{what} left {names:?}");
}

#[test]
fn sigint_while_writing_leaves_nothing_behind() {
    let (_scene, dir, status) = signal_while_writing("sigint", "INT");
    assert_nothing_left_over(dir.path(), "SIGINT");
    assert_eq!(status.code(), Some(128 + 2), "{status}");
}

#[test]
fn sigterm_while_writing_leaves_nothing_behind() {
    let (_scene, dir, status) = signal_while_writing("sigterm", "TERM");
    assert_nothing_left_over(dir.path(), "SIGTERM");
    assert_eq!(status.code(), Some(128 + 15), "{status}");
}

#[test]
fn sigkill_while_writing_leaves_nothing_past_the_next_write() {
    let (scene_dir, dir, status) = signal_while_writing("sigkill", "KILL");
    assert_eq!(status.signal(), Some(9), "{status}");
    // With O_TMPFILE nothing is left at all; without it, the next write of the same
    // output (a small one) removes the temporary file.
    let scene = scene_dir.path().join("plane.toml");
    let run = specula(
        dir.path(),
        &[
            "render",
            scene.to_str().unwrap(),
            "--backend",
            "cpu",
            "-o",
            "big.exr",
        ],
    );
    assert!(run.0.success(), "{}", run.1);
    assert_eq!(names_in(dir.path()), ["big.exr"]);
}

#[test]
fn a_write_past_the_file_size_limit_is_one_line_and_leaves_nothing() {
    let dir = TempDir::new("hostile-outputs-efbig");
    // `ulimit -f 1` is 512 bytes or 1 KiB depending on the shell; the PNG is about 14 KB.
    let mut command = Command::new("sh");
    command.args([
        "-c",
        r#"ulimit -f 1 && exec "$0" render --backend cpu --width 160 --height 120 -o u.png"#,
        env!("CARGO_BIN_EXE_specula"),
    ]);
    let run = run_in(dir.path(), command);
    assert_refused("ulimit -f 1", &run, &["u.png", "too large"]);
    assert!(
        names_in(dir.path()).is_empty(),
        "{:?}",
        names_in(dir.path())
    );
}

#[test]
fn an_extension_that_does_not_name_the_format_is_refused_before_any_work() {
    let dir = TempDir::new("hostile-outputs-extensions");
    // Every input named here is missing: a refusal that names the output came first.
    let cases: [(&[&str], &str); 5] = [
        (&["merge", "missing.png", "-o", "x.jpg"], "x.jpg"),
        (
            &[
                "diff",
                "missing-a.png",
                "missing-b.png",
                "--heatmap",
                "h.jpg",
            ],
            "h.jpg",
        ),
        (
            &["render", "missing.toml", "--bit-depth", "16", "-o", "x.exr"],
            "x.exr",
        ),
        (
            &["render", "missing.toml", "--bit-depth", "16", "-o", "x.hdr"],
            "x.hdr",
        ),
        (
            &["render", "missing.toml", "--bit-depth", "12", "-o", "x.png"],
            "x.png",
        ),
    ];
    for (args, output) in cases {
        let run = specula(dir.path(), args);
        let what = format!("specula {}", args.join(" "));
        assert_refused(&what, &run, &[output]);
        assert!(!run.1.contains("missing"), "{what}: {}", run.1);
    }
    assert!(
        names_in(dir.path()).is_empty(),
        "{:?}",
        names_in(dir.path())
    );
}

/// The record of a piece that is right for an 8 × 8 frame's crop `crop` (x0, y0, x1, y1).
fn record(crop: [u32; 4]) -> Value {
    json!({
        "scene_hash": "0123456789abcdef",
        "frame_width": 8,
        "frame_height": 8,
        "crop": {"x0": crop[0], "y0": crop[1], "x1": crop[2], "y1": crop[3]},
        "srgb": false,
        "bit_depth": 8,
        "backend": "cpu",
    })
}

/// Writes an 8-bit PNG of `width` × `height` in `color` (RGB or grayscale) carrying
/// `record` as its specula metadata; returns its samples.
fn write_piece(
    path: &Path,
    width: u32,
    height: u32,
    color: png::ColorType,
    record: &Value,
) -> Vec<u8> {
    let channels = if color == png::ColorType::Rgb { 3 } else { 1 };
    let samples: Vec<u8> = (0..width * height * channels)
        .map(|i| (i * 7 % 251) as u8)
        .collect();
    let file = std::fs::File::create(path).unwrap();
    let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), width, height);
    encoder.set_color(color);
    encoder.set_depth(png::BitDepth::Eight);
    encoder
        .add_text_chunk("specula".into(), record.to_string())
        .unwrap();
    let mut writer = encoder.write_header().unwrap();
    writer.write_image_data(&samples).unwrap();
    writer.finish().unwrap();
    samples
}

#[test]
fn every_field_of_a_pieces_record_is_checked() {
    let dir = TempDir::new("hostile-outputs-merge-bad");
    let rgb = png::ColorType::Rgb;
    let good = write_piece(
        &dir.path().join("good.png"),
        8,
        8,
        rgb,
        &record([0, 0, 8, 8]),
    );
    assert_eq!(good.len(), 8 * 8 * 3);
    let edited = |edit: &dyn Fn(&mut Value)| {
        let mut r = record([0, 0, 8, 8]);
        edit(&mut r);
        r
    };
    // (file, width, height, colour, record): one edit each to the good piece.
    let cases: Vec<(&str, u32, u32, png::ColorType, Value)> = vec![
        ("reversed.png", 8, 8, rgb, record([10, 10, 5, 5])),
        ("past-the-frame.png", 16, 8, rgb, record([0, 0, 16, 8])),
        ("empty-crop.png", 8, 8, rgb, record([3, 0, 3, 8])),
        (
            "wide-frame.png",
            8,
            8,
            rgb,
            edited(&|r: &mut Value| r["frame_width"] = json!(4_294_967_295u32)),
        ),
        (
            "huge-frame.png",
            8,
            8,
            rgb,
            edited(&|r: &mut Value| {
                r["frame_width"] = json!(200_000);
                r["frame_height"] = json!(200_000);
            }),
        ),
        (
            "zero-frame.png",
            8,
            8,
            rgb,
            edited(&|r: &mut Value| r["frame_height"] = json!(0)),
        ),
        (
            "grayscale.png",
            8,
            8,
            png::ColorType::Grayscale,
            record([0, 0, 8, 8]),
        ),
        (
            "sixteen-on-eight.png",
            8,
            8,
            rgb,
            edited(&|r: &mut Value| r["bit_depth"] = json!(16)),
        ),
        (
            "twelve-bits.png",
            8,
            8,
            rgb,
            edited(&|r: &mut Value| r["bit_depth"] = json!(12)),
        ),
        ("wrong-size.png", 8, 4, rgb, record([0, 0, 8, 8])),
    ];
    for (name, width, height, color, record) in &cases {
        write_piece(&dir.path().join(name), *width, *height, *color, record);
        let run = specula(dir.path(), &["merge", name, "-o", "m.png"]);
        assert_refused(&format!("merge {name}"), &run, &[*name]);
        // With the good piece beside it, the bad one is still what is refused.
        let run = specula(dir.path(), &["merge", "good.png", name, "-o", "m.png"]);
        assert_refused(&format!("merge good.png {name}"), &run, &[*name]);
        assert!(!dir.path().join("m.png").exists(), "{name}: merged");
    }

    // A FIFO is refused without blocking.
    let fifo = Command::new("mkfifo")
        .arg(dir.path().join("fifo.png"))
        .status()
        .unwrap();
    assert!(fifo.success());
    let run = specula(dir.path(), &["merge", "fifo.png", "-o", "m.png"]);
    assert_refused("merge fifo.png", &run, &["fifo.png", "not a regular file"]);

    // Each bad piece on a line of its own.
    let (status, stderr) = specula(
        dir.path(),
        &[
            "merge",
            "reversed.png",
            "good.png",
            "grayscale.png",
            "-o",
            "m.png",
        ],
    );
    assert!(!status.success() && status.code() != Some(101), "{stderr}");
    let lines: Vec<&str> = stderr.trim_end().lines().collect();
    assert_eq!(lines.len(), 2, "{stderr}");
    assert!(lines[0].starts_with("error: reversed.png: "), "{stderr}");
    assert!(lines[1].starts_with("error: grayscale.png: "), "{stderr}");
    assert!(!dir.path().join("m.png").exists());
}
