//! The default scene against the image committed beside the README
//! (`tests/data/default_scene.png`), so a change to the renderer or the scene that alters
//! the picture is noticed. Same bar as the GPU-vs-CPU tests: at most 0.1% of pixels over
//! 2/255 and 0.01% over 8/255.

use std::path::Path;

use specula::image_io::{quantize, read_png_rgb8};
use specula::{RenderOptions, prepare};

#[test]
fn default_scene_matches_the_committed_picture() {
    let scene = specula::scene::builtin::default_scene().unwrap();
    let prepared = prepare(&scene, &RenderOptions::default()).unwrap();
    let (image, _) = crate::common::cpu_render(&prepared, &|_| {});
    let (w, h, golden) = read_png_rgb8(Path::new("tests/data/default_scene.png")).unwrap();
    assert_eq!((w, h), (image.width, image.height));
    let mut over_2 = 0;
    let mut over_8 = 0;
    for (i, p) in image.pixels.iter().enumerate() {
        let d = (0..3)
            .map(|c| quantize(p[c], scene.render.srgb).abs_diff(golden[3 * i + c]))
            .max()
            .unwrap_or(0);
        over_2 += (d > 2) as usize;
        over_8 += (d > 8) as usize;
    }
    let n = image.pixels.len() as f64;
    assert!(
        over_2 as f64 / n <= 0.001 && over_8 as f64 / n <= 0.0001,
        "{over_2} pixels over 2/255, {over_8} over 8/255 (re-render tests/data/default_scene.png if the change is intended)"
    );
}
