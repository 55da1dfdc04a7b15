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

/// What `specula diff` reports of two images of the same size. Differences are in levels
/// of 255: 8- and 16-bit images are compared as their values in [0, 1] times 255, HDR and
/// EXR images as their linear values times 255.
#[derive(Clone, Debug, PartialEq)]
pub struct DiffReport {
    pub width: u32,
    pub height: u32,
    /// Largest difference of any channel of any pixel.
    pub max_difference: f64,
    /// Pixels whose largest channel difference exceeds the threshold.
    pub pixels_over: usize,
    /// `pixels_over` as a share of all pixels.
    pub fraction_over: f64,
    /// Root-mean-square difference over all channels.
    pub rmse: f64,
    /// Peak signal-to-noise ratio for a peak of 255, in dB (infinite for equal images).
    pub psnr_db: f64,
    /// Per pixel, the largest channel difference.
    pub per_pixel: Vec<f32>,
}

/// Compares two RGB images given as `width × height × 3` values in [0, 1] (or linear
/// HDR values); `threshold` is in levels of 255.
pub fn diff_rgb(a: &[f32], b: &[f32], width: u32, height: u32, threshold: f64) -> DiffReport {
    assert_eq!(a.len(), b.len(), "images differ in size");
    let mut per_pixel = Vec::with_capacity(a.len() / 3);
    let mut sum_squares = 0f64;
    let mut max_difference = 0f64;
    for (pa, pb) in a.chunks_exact(3).zip(b.chunks_exact(3)) {
        let mut pixel_max = 0f64;
        for c in 0..3 {
            let d = ((pa[c] as f64 - pb[c] as f64) * 255.0).abs();
            let d = if d.is_nan() { f64::INFINITY } else { d };
            pixel_max = pixel_max.max(d);
            sum_squares += d * d;
        }
        max_difference = max_difference.max(pixel_max);
        per_pixel.push(pixel_max as f32);
    }
    let pixels_over = per_pixel.iter().filter(|&&d| d as f64 > threshold).count();
    let rmse = (sum_squares / a.len().max(1) as f64).sqrt();
    DiffReport {
        width,
        height,
        max_difference,
        pixels_over,
        fraction_over: pixels_over as f64 / per_pixel.len().max(1) as f64,
        rmse,
        psnr_db: if rmse == 0.0 {
            f64::INFINITY
        } else {
            20.0 * (255.0 / rmse).log10()
        },
        per_pixel,
    }
}

/// A heat map of a [`DiffReport`] as 8-bit RGB over a faint grey copy of `under` (RGB in
/// [0, 1], the first image): grey where the images agree, dark blue
/// up to the threshold, then red to yellow to white at four times the threshold and more.
pub fn heatmap(report: &DiffReport, threshold: f64, under: &[f32]) -> Vec<u8> {
    let threshold = threshold.max(1e-6);
    report
        .per_pixel
        .iter()
        .zip(under.chunks_exact(3))
        .flat_map(|(&d, rgb)| {
            let d = d as f64;
            // A faint grey copy of the image shows where each difference lies.
            let luma = 0.2126 * rgb[0] as f64 + 0.7152 * rgb[1] as f64 + 0.0722 * rgb[2] as f64;
            let faint = (FAINT * luma.clamp(0.0, 1.0)) as u8;
            if d == 0.0 {
                [faint, faint, faint]
            } else if d <= threshold {
                [faint, faint, (64.0 + 96.0 * d / threshold) as u8]
            } else {
                let t = ((d - threshold) / (3.0 * threshold)).min(1.0);
                let ramp = |x: f64| (255.0 * x.clamp(0.0, 1.0)) as u8;
                [
                    ramp(0.5 + 1.5 * t),
                    ramp(2.0 * t - 0.5),
                    ramp(3.0 * t - 2.0),
                ]
            }
        })
        .collect()
}

/// The brightest level of the grey copy under a heat map: dim enough that the blues of
/// differences within the threshold (64 and up) stand out.
const FAINT: f64 = 56.0;
