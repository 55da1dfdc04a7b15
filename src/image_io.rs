//! The linear frame buffer and its encoding to files.

use std::io::Write;
use std::path::Path;

use glam::Vec3;
use image::ImageEncoder;

use crate::error::Error;

/// A linear-RGB image, row-major from the top-left pixel.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<Vec3>,
}

impl Image {
    pub fn pixel(&self, x: u32, y: u32) -> Vec3 {
        self.pixels[(y * self.width + x) as usize]
    }

    /// The image as 8-bit RGB, clamped to [0, 1], sRGB-encoded when `srgb`, rounded to the
    /// nearest level.
    pub fn to_rgb8(&self, srgb: bool) -> Vec<u8> {
        self.pixels
            .iter()
            .flat_map(|p| p.to_array())
            .map(|c| quantize(c, srgb))
            .collect()
    }
}

/// One linear channel to an 8-bit level: clamp to [0, 1], optionally encode with the sRGB
/// transfer function (IEC 61966-2-1), round to nearest. NaN becomes 0.
pub fn quantize(linear: f32, srgb: bool) -> u8 {
    let c = if linear.is_nan() {
        0.0
    } else {
        linear.clamp(0.0, 1.0)
    };
    let encoded = if srgb { srgb_encode(c) } else { c };
    (encoded * 255.0 + 0.5).floor() as u8
}

/// The sRGB transfer function for `c` in [0, 1].
pub fn srgb_encode(c: f32) -> f32 {
    if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// Writes `image` as an 8-bit PNG. The file appears under `path` only once complete:
/// it is written beside it under a temporary name and renamed.
pub fn write_png(path: &Path, image: &Image, srgb: bool) -> Result<(), Error> {
    let rgb = image.to_rgb8(srgb);
    let mut encoded = Vec::new();
    image::codecs::png::PngEncoder::new(&mut encoded)
        .write_image(
            &rgb,
            image.width,
            image.height,
            image::ExtendedColorType::Rgb8,
        )
        .map_err(|e| Error::scene(path, format!("cannot encode PNG: {e}")))?;
    write_atomically(path, &encoded)
}

/// Writes `bytes` to a temporary file beside `path`, then renames it over `path`.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let name = path
        .file_name()
        .ok_or_else(|| Error::scene(path, "not a file name"))?;
    let temporary = dir.join(format!(
        ".{}.{}.tmp",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = (|| {
        let mut file = std::fs::File::create(&temporary)?;
        file.write_all(bytes)?;
        file.sync_all()?;
        std::fs::rename(&temporary, path)
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&temporary);
        Error::io(path, e)
    })
}

/// Reads an 8-bit RGB PNG (as written by [`write_png`]), for comparisons.
pub fn read_png_rgb8(path: &Path) -> Result<(u32, u32, Vec<u8>), Error> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let decoder = image::codecs::png::PngDecoder::new(std::io::BufReader::new(file))
        .map_err(|e| Error::scene(path, format!("cannot decode PNG: {e}")))?;
    let image = image::DynamicImage::from_decoder(decoder)
        .map_err(|e| Error::scene(path, format!("cannot decode PNG: {e}")))?;
    let rgb = image.to_rgb8();
    Ok((rgb.width(), rgb.height(), rgb.into_raw()))
}

/// Reads any image the renderer writes (PNG of 8 or 16 bits, and HDR or EXR where
/// enabled) as RGB `f32`: `[0, 1]` for integer formats, linear values for float ones.
pub fn read_rgb_f32(path: &Path) -> Result<(u32, u32, Vec<f32>), Error> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let image = image::load_from_memory(&bytes)
        .map_err(|e| Error::scene(path, format!("cannot decode image: {e}")))?;
    let rgb = image.to_rgb32f();
    Ok((rgb.width(), rgb.height(), rgb.into_raw()))
}

/// Writes 8-bit RGB bytes as a PNG, atomically.
pub fn write_rgb8_png(path: &Path, width: u32, height: u32, rgb: &[u8]) -> Result<(), Error> {
    let mut encoded = Vec::new();
    image::codecs::png::PngEncoder::new(&mut encoded)
        .write_image(rgb, width, height, image::ExtendedColorType::Rgb8)
        .map_err(|e| Error::scene(path, format!("cannot encode PNG: {e}")))?;
    write_atomically(path, &encoded)
}
