//! Comparing two images as a user sees them: 8-bit levels after encoding, per channel.

use crate::image_io::{Image, quantize};

/// How two images differ, in 8-bit levels of the encoded output.
#[derive(Clone, Debug, PartialEq)]
pub struct Comparison {
    pub pixel_count: usize,
    /// Largest difference of any channel of any pixel, in levels out of 255.
    pub max_difference: u8,
    /// Pixels whose largest channel difference exceeds each threshold, with their
    /// index, for the thresholds given to [`compare`].
    pub over: Vec<(u8, Vec<usize>)>,
    /// Root-mean-square difference over all channels, in levels.
    pub rmse: f64,
}

impl Comparison {
    /// Share of pixels over `threshold` (which must be one of those compared against).
    pub fn fraction_over(&self, threshold: u8) -> f64 {
        self.over
            .iter()
            .find(|(t, _)| *t == threshold)
            .map_or(0.0, |(_, p)| {
                p.len() as f64 / self.pixel_count.max(1) as f64
            })
    }

    /// Indices of the pixels over `threshold`.
    pub fn pixels_over(&self, threshold: u8) -> &[usize] {
        self.over
            .iter()
            .find(|(t, _)| *t == threshold)
            .map_or(&[], |(_, p)| p.as_slice())
    }
}

/// Compares `a` and `b` (of equal size) after quantising both as [`Image::to_rgb8`] does,
/// listing the pixels whose largest channel difference exceeds each of `thresholds`.
pub fn compare(a: &Image, b: &Image, srgb: bool, thresholds: &[u8]) -> Comparison {
    assert_eq!(
        (a.width, a.height),
        (b.width, b.height),
        "images differ in size"
    );
    let mut over: Vec<(u8, Vec<usize>)> = thresholds.iter().map(|&t| (t, Vec::new())).collect();
    let mut max_difference = 0u8;
    let mut sum_squares = 0f64;
    for (i, (pa, pb)) in a.pixels.iter().zip(&b.pixels).enumerate() {
        let mut pixel_max = 0u8;
        for c in 0..3 {
            let d = quantize(pa[c], srgb).abs_diff(quantize(pb[c], srgb));
            pixel_max = pixel_max.max(d);
            sum_squares += (d as f64) * (d as f64);
        }
        max_difference = max_difference.max(pixel_max);
        for (t, list) in &mut over {
            if pixel_max > *t {
                list.push(i);
            }
        }
    }
    Comparison {
        pixel_count: a.pixels.len(),
        max_difference,
        over,
        rmse: (sum_squares / (3 * a.pixels.len().max(1)) as f64).sqrt(),
    }
}
