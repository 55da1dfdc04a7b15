//! `specula diff`: its figures on images whose differences are known, and its exit codes.

use std::path::PathBuf;

/// The folder the test images go in.
fn dir() -> PathBuf {
    crate::common::scratch_dir("diff")
}

fn png(name: &str, width: u32, height: u32, f: impl Fn(u32, u32) -> [u8; 3]) -> PathBuf {
    let path = dir().join(name);
    image::RgbImage::from_fn(width, height, |x, y| image::Rgb(f(x, y)))
        .save(&path)
        .unwrap();
    path
}

fn diff(args: &[&std::ffi::OsStr]) -> (i32, String, String) {
    let out = crate::common::specula_command()
        .arg("diff")
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn figures_and_exit_codes() {
    let a = png("a.png", 10, 10, |_, _| [100, 100, 100]);
    // 5 of 100 pixels differ by 3 levels in one channel, one of them by 10.
    let b = png("b.png", 10, 10, |x, y| match (x, y) {
        (0, 0) => [110, 100, 100],
        (1..=4, 0) => [100, 103, 100],
        _ => [100, 100, 100],
    });
    let heat = dir().join("heat.png");
    let (code, out, _) = diff(&[
        a.as_os_str(),
        b.as_os_str(),
        "--heatmap".as_ref(),
        heat.as_os_str(),
    ]);
    assert_eq!(code, 1, "{out}");
    assert!(out.contains("max difference: 10.000/255"), "{out}");
    assert!(out.contains("over 2/255: 5 pixels (5.0000%)"), "{out}");
    // RMSE over 300 channel values: sqrt((100 + 4 × 9) / 300) = 0.6733.
    assert!(out.contains("RMSE: 0.6733/255"), "{out}");
    let (w, h, heat_pixels) = specula::image_io::read_png_rgb8(&heat).unwrap();
    assert_eq!((w, h), (10, 10));
    // Where the images agree, a faint grey copy of the first: 56/255 at white, so
    // ⌊56 × 100/255⌋ = 21 here; beyond the threshold, the ramp from red to white.
    assert_eq!(heat_pixels[3 * 55..3 * 56], [21, 21, 21]);
    // Pixel (0, 0) differs by 10 levels, over four times the threshold: white.
    assert_eq!(heat_pixels[..3], [255, 255, 255]);

    let (code, ..) = diff(&[
        a.as_os_str(),
        b.as_os_str(),
        "--allow".as_ref(),
        "0.05".as_ref(),
    ]);
    assert_eq!(code, 0);
    let (code, ..) = diff(&[
        a.as_os_str(),
        b.as_os_str(),
        "--threshold".as_ref(),
        "10".as_ref(),
    ]);
    assert_eq!(code, 0);
    let (code, out, _) = diff(&[a.as_os_str(), a.as_os_str()]);
    assert_eq!(code, 0);
    assert!(out.contains("PSNR: inf dB"), "{out}");

    let small = png("small.png", 5, 5, |_, _| [0, 0, 0]);
    let (code, _, err) = diff(&[a.as_os_str(), small.as_os_str()]);
    assert_eq!(code, 2);
    assert!(
        err.contains("is 10x10 but") && err.trim_end().lines().count() == 1,
        "{err}"
    );
    let (code, _, err) = diff(&[a.as_os_str(), dir().join("missing.png").as_os_str()]);
    assert_eq!(code, 2);
    assert!(err.contains("missing.png"), "{err}");
}
