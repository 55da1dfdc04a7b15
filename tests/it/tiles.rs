//! Frames split with --tile and --crop and merged again equal the whole render bit for
//! bit, on each backend; pieces that do not belong together are refused.

use std::path::PathBuf;
use std::process::Output;

/// The folder these tests render into.
fn dir() -> PathBuf {
    crate::common::scratch_dir("tiles")
}

/// Runs `specula <args>` in [`dir`].
fn specula(args: &[&str]) -> Output {
    crate::common::specula_in(&dir(), args)
}

fn ok(args: &[&str]) {
    let out = specula(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn pixels(name: &str) -> Vec<u8> {
    image::open(dir().join(name)).unwrap().to_rgb8().into_raw()
}

/// Whether the GPU half runs: under CI a missing device fails the test instead.
fn gpu_present() -> bool {
    crate::common::gpu_renderer(&Default::default(), "the GPU tile tests").is_some()
}

#[test]
fn merged_tiles_equal_the_whole_frame_on_each_backend() {
    let size = ["--width", "200", "--height", "110", "--spp", "2"];
    let mut backends = vec!["cpu"];
    if gpu_present() {
        backends.push("gpu");
    } else {
        eprintln!("\n*** SKIPPED the GPU half: no Vulkan device ***\n");
    }
    for backend in backends {
        let whole = format!("whole-{backend}.png");
        ok(&[
            &["render", "--backend", backend, "-o", &whole][..],
            &size[..],
        ]
        .concat());
        let mut pieces = Vec::new();
        for i in 0..3 {
            let piece = format!("tile{i}-{backend}.png");
            let tile = format!("{i}/3");
            ok(&[
                &[
                    "render",
                    "--backend",
                    backend,
                    "--tile",
                    &tile,
                    "-o",
                    &piece,
                ][..],
                &size[..],
            ]
            .concat());
            pieces.push(piece);
        }
        // And an uneven split from crops, merged in another order.
        let crops = ["0,0,120,50", "120,0,200,50", "0,50,200,110"];
        let mut crop_pieces = Vec::new();
        for (i, crop) in crops.iter().enumerate() {
            let piece = format!("crop{i}-{backend}.png");
            ok(&[
                &["render", "--backend", backend, "--crop", crop, "-o", &piece][..],
                &size[..],
            ]
            .concat());
            crop_pieces.push(piece);
        }
        crop_pieces.reverse();
        for (list, merged) in [(&pieces, "merged-tiles"), (&crop_pieces, "merged-crops")] {
            let merged = format!("{merged}-{backend}.png");
            let mut args = vec!["merge"];
            args.extend(list.iter().map(String::as_str));
            args.extend(["-o", merged.as_str()]);
            ok(&args);
            assert!(
                pixels(&merged) == pixels(&whole),
                "{backend}: {merged} differs"
            );
        }
    }
}

#[test]
fn pieces_that_do_not_belong_together_are_refused() {
    let size = ["--width", "64", "--height", "40", "--backend", "cpu"];
    let render = |extra: &[&str], name: &str| {
        ok(&[&["render", "-o", name][..], &size[..], extra].concat());
    };
    render(&["--tile", "0/2"], "a0.png");
    render(&["--tile", "1/2", "--shading", "flat"], "b1.png");
    render(&["--crop", "0,10,64,40"], "overlap.png");
    let merge = |pieces: &[&str]| {
        let mut args = vec!["merge"];
        args.extend(pieces);
        args.extend(["-o", "m.png"]);
        let out = specula(&args);
        assert!(!out.status.success(), "{pieces:?} merged");
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    assert!(merge(&["a0.png", "b1.png"]).contains("does not belong"));
    assert!(merge(&["a0.png"]).contains("uncovered"));
    assert!(merge(&["a0.png", "overlap.png"]).contains("overlaps"));
    std::fs::write(dir().join("plain.png"), b"not a png").unwrap();
    assert!(merge(&["plain.png"]).contains("plain.png"));

    for bad in [["--tile", "2/2"], ["--crop", "0,0,65,10"]] {
        let out = specula(&[&["render", "-o", "bad.png"][..], &size[..], &bad[..]].concat());
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            !out.status.success() && stderr.trim_end().lines().count() == 1,
            "{stderr}"
        );
    }
}

/// Two coplanar grids of triangles, the second rotated, offset and cut along the other
/// diagonal: where they overlap, each pixel shows whichever face the BVH walk meets first
/// at the same distance, and the two meshes' leaves interleave, so that the order depends
/// on which rays share a packet.
fn coplanar_grids() -> String {
    let grid = |n: usize, (lo, hi): (f32, f32), angle: f32, flip: bool, material: &str| {
        let (sin, cos) = angle.sin_cos();
        let mut positions = Vec::new();
        for j in 0..=n {
            for i in 0..=n {
                let (x, y) = (
                    lo + (hi - lo) * i as f32 / n as f32,
                    lo + (hi - lo) * j as f32 / n as f32,
                );
                positions.push(format!(
                    "[{}, {}, 0.0]",
                    cos * x - sin * y,
                    sin * x + cos * y
                ));
            }
        }
        let mut indices = Vec::new();
        for j in 0..n {
            for i in 0..n {
                let a = j * (n + 1) + i;
                let (b, d, e) = (a + 1, a + n + 1, a + n + 2);
                if flip {
                    indices.push(format!("[{a}, {b}, {e}], [{a}, {e}, {d}]"));
                } else {
                    indices.push(format!("[{a}, {b}, {d}], [{b}, {e}, {d}]"));
                }
            }
        }
        format!(
            "[[mesh]]\npositions = [{}]\nindices = [{}]\nmaterial = \"{material}\"\n",
            positions.join(", "),
            indices.join(", ")
        )
    };
    format!(
        r#"
        [camera]
        eye = [0.3, 0.4, 3.0]
        target = [0.0, 0.0, 0.0]
        fov_y_deg = 45.0
        width = 200
        height = 110
        [[material]]
        name = "red"
        diffuse = [0.9, 0.1, 0.1]
        [[material]]
        name = "blue"
        diffuse = [0.1, 0.1, 0.9]
        [[light]]
        position = [1.0, 2.0, 3.0, 1.0]
{}{}"#,
        grid(16, (-1.0, 1.0), 0.0, false, "red"),
        grid(13, (-1.05, 0.95), 0.07, true, "blue")
    )
}

/// Where two coplanar faces overlap, which one a pixel shows depends on rounding and on
/// the order the BVH is walked in; crops that start off the CPU's packet grid must still
/// reproduce the whole frame. (The CPU's packets aligned to the crop instead of the frame
/// change 13 of these pixels.)
#[test]
fn crops_of_coplanar_faces_equal_the_whole_frame_on_the_cpu() {
    std::fs::write(dir().join("zfight.toml"), coplanar_grids()).unwrap();
    let scene = "zfight.toml";
    ok(&[
        "render",
        scene,
        "--backend",
        "cpu",
        "-o",
        "zfight-whole.png",
    ]);
    // Both meshes show: the generated scene is the one meant.
    let whole = pixels("zfight-whole.png");
    let (red, blue) = whole.chunks(3).fold((0, 0), |(r, b), p| {
        let (red, blue) = (u32::from(p[0]), u32::from(p[2]));
        (
            r + usize::from(red > 2 * blue),
            b + usize::from(blue > 2 * red),
        )
    });
    assert!(
        red > 1000 && blue > 1000,
        "{red} red and {blue} blue pixels"
    );
    let crops = ["0,0,37,110", "37,0,101,60", "101,0,200,60", "37,60,200,110"];
    let mut args = vec!["merge".to_string()];
    for (i, crop) in crops.iter().enumerate() {
        let piece = format!("zfight-crop{i}.png");
        ok(&[
            "render",
            scene,
            "--backend",
            "cpu",
            "--crop",
            crop,
            "-o",
            &piece,
        ]);
        args.push(piece);
    }
    args.extend(["-o".into(), "zfight-merged.png".into()]);
    ok(&args.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(pixels("zfight-merged.png") == pixels("zfight-whole.png"));
}
