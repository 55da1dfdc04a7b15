//! The linear frame buffer and its encoding to files.

use std::path::Path;

use glam::Vec3;
use image::ImageEncoder;

use crate::error::Error;
pub use crate::output::write_atomically;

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

/// What a file name's extension asks the image to be written as.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutputFormat {
    /// 8-bit PNG, clamped to [0, 1], optionally sRGB-encoded.
    Png8,
    /// 16-bit PNG, likewise.
    Png16,
    /// OpenEXR, 32-bit float RGB, linear and unclamped.
    Exr,
    /// Radiance RGBE, linear and unclamped.
    Hdr,
}

impl OutputFormat {
    /// The format for `path`'s extension (`.png`, `.exr`, `.hdr`) and a PNG bit depth
    /// (8 when `None`). A bit depth given for EXR or HDR, which hold floating-point
    /// values, is refused, as is any other extension: the format always follows the
    /// extension.
    pub fn for_path(path: &Path, png_bit_depth: Option<u8>) -> Result<OutputFormat, Error> {
        match (extension(path).as_deref(), png_bit_depth) {
            (Some("png"), None | Some(8)) => Ok(OutputFormat::Png8),
            (Some("png"), Some(16)) => Ok(OutputFormat::Png16),
            (Some("png"), Some(d)) => Err(Error::scene(
                path,
                format!("--bit-depth {d}: a PNG has 8 or 16 bits per channel"),
            )),
            (Some("exr"), None) => Ok(OutputFormat::Exr),
            (Some("hdr"), None) => Ok(OutputFormat::Hdr),
            (Some(float @ ("exr" | "hdr")), Some(d)) => Err(Error::scene(
                path,
                format!(
                    "--bit-depth {d} is for PNG outputs; a .{float} file holds floating-point values"
                ),
            )),
            _ => Err(Error::scene(
                path,
                "unknown image format (expected .png, .exr or .hdr)",
            )),
        }
    }

    /// The format in words, for messages.
    fn name(self) -> &'static str {
        match self {
            OutputFormat::Png8 => "8-bit PNG",
            OutputFormat::Png16 => "16-bit PNG",
            OutputFormat::Exr => "OpenEXR image",
            OutputFormat::Hdr => "Radiance HDR image",
        }
    }

    /// The bit depth [`OutputFormat::for_path`] takes for this format.
    fn png_bit_depth(self) -> u8 {
        if self == OutputFormat::Png16 { 16 } else { 8 }
    }
}

/// `path`'s extension, lower case.
fn extension(path: &Path) -> Option<String> {
    path.extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
}

/// Refuses `path` unless its extension is `.png`: for the outputs that are PNGs whatever
/// they are asked for (a merged frame, a heat map), before any work is done.
pub fn require_png_extension(path: &Path) -> Result<(), Error> {
    match extension(path).as_deref() {
        Some("png") => Ok(()),
        _ => Err(Error::scene(
            path,
            "this output is a PNG: its name must end in .png",
        )),
    }
}

/// Writes `image` in `format` (PNG encodings clamp and, when `srgb`, encode; EXR and HDR
/// keep the linear values). The file appears under `path` only once complete.
pub fn write_image(
    path: &Path,
    image: &Image,
    srgb: bool,
    format: OutputFormat,
) -> Result<(), Error> {
    let png_bit_depth = match format {
        OutputFormat::Png8 | OutputFormat::Png16 => Some(format.png_bit_depth()),
        OutputFormat::Exr | OutputFormat::Hdr => None,
    };
    if OutputFormat::for_path(path, png_bit_depth)? != format {
        return Err(Error::scene(
            path,
            format!(
                "its extension does not ask for the {} being written",
                format.name()
            ),
        ));
    }
    let encode_error =
        |e: image::ImageError| Error::scene(path, format!("cannot encode image: {e}"));
    let mut encoded = Vec::new();
    match format {
        OutputFormat::Png8 | OutputFormat::Png16 => {
            let depth = format.png_bit_depth();
            let samples = png_samples(image, srgb, depth);
            return write_png_samples(path, image.width, image.height, depth, &samples, None);
        }
        OutputFormat::Exr => {
            let floats: Vec<f32> = image.pixels.iter().flat_map(|p| p.to_array()).collect();
            image::codecs::openexr::OpenExrEncoder::new(std::io::Cursor::new(&mut encoded))
                .write_image(
                    bytemuck::cast_slice(&floats),
                    image.width,
                    image.height,
                    image::ExtendedColorType::Rgb32F,
                )
                .map_err(encode_error)?;
        }
        OutputFormat::Hdr => {
            let pixels: Vec<image::Rgb<f32>> = image
                .pixels
                .iter()
                .map(|p| {
                    // RGBE shares one 8-bit exponent: a pixel below its smallest one
                    // (about 2^-128) would wrap around to a huge value, so it is black.
                    let p = p.max(Vec3::ZERO);
                    let p = if p.max_element() < MIN_RGBE {
                        Vec3::ZERO
                    } else {
                        p
                    };
                    image::Rgb(p.to_array())
                })
                .collect();
            image::codecs::hdr::HdrEncoder::new(&mut encoded)
                .encode(&pixels, image.width as usize, image.height as usize)
                .map_err(encode_error)?;
        }
    }
    write_atomically(path, &encoded)
}

/// Below this, a Radiance HDR pixel is written black (the encoding's convention).
const MIN_RGBE: f32 = 1e-32;

/// One linear channel to a 16-bit level, as [`quantize`] does for 8 bits.
pub fn quantize16(linear: f32, srgb: bool) -> u16 {
    let c = if linear.is_nan() {
        0.0
    } else {
        linear.clamp(0.0, 1.0)
    };
    let encoded = if srgb { srgb_encode(c) } else { c };
    (encoded * 65535.0 + 0.5).floor() as u16
}

/// Writes `image` as an 8-bit PNG. The file appears under `path` only once complete:
/// it is written beside it under a temporary name and renamed.
pub fn write_png(path: &Path, image: &Image, srgb: bool) -> Result<(), Error> {
    write_png_samples(
        path,
        image.width,
        image.height,
        8,
        &image.to_rgb8(srgb),
        None,
    )
}

/// The samples of `image` as a PNG of `bit_depth` (8 or 16) stores them: levels as
/// [`quantize`] and [`quantize16`] make them, 16-bit ones big-endian.
pub fn png_samples(image: &Image, srgb: bool, bit_depth: u8) -> Vec<u8> {
    if bit_depth == 16 {
        image
            .pixels
            .iter()
            .flat_map(|p| p.to_array())
            .flat_map(|c| quantize16(c, srgb).to_be_bytes())
            .collect()
    } else {
        image.to_rgb8(srgb)
    }
}

/// Encodes RGB `samples` (as [`png_samples`] lays them out) as a PNG of `bit_depth`, with
/// an optional `tEXt` chunk `(keyword, text)`, and writes it atomically to `path`, which
/// must end in `.png`. Every PNG the renderer writes goes through here.
pub fn write_png_samples(
    path: &Path,
    width: u32,
    height: u32,
    bit_depth: u8,
    samples: &[u8],
    text: Option<(&str, String)>,
) -> Result<(), Error> {
    require_png_extension(path)?;
    let fail = |e: png::EncodingError| Error::scene(path, format!("cannot encode PNG: {e}"));
    let mut bytes = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut bytes, width, height);
        encoder.set_color(png::ColorType::Rgb);
        // fdeflate's PNG-tuned compression: several times faster than the default for
        // files a few percent larger.
        encoder.set_compression(png::Compression::Fast);
        encoder.set_depth(if bit_depth == 16 {
            png::BitDepth::Sixteen
        } else {
            png::BitDepth::Eight
        });
        if let Some((keyword, text)) = text {
            encoder
                .add_text_chunk(keyword.to_string(), text)
                .map_err(fail)?;
        }
        let mut writer = encoder.write_header().map_err(fail)?;
        writer.write_image_data(samples).map_err(fail)?;
        writer.finish().map_err(fail)?;
    }
    write_atomically(path, &bytes)
}

/// Largest image file read back for comparisons: the largest frame as 16-bit PNG, about.
const MAX_IMAGE_FILE_BYTES: u64 = crate::tiles::MAX_PIECE_FILE_BYTES;

/// Reads an 8-bit RGB PNG (as written by [`write_png`]), for comparisons. Regular files
/// only, as every input the renderer reads; decoding keeps the `image` crate's default
/// allocation limit.
pub fn read_png_rgb8(path: &Path) -> Result<(u32, u32, Vec<u8>), Error> {
    let bytes = crate::scene::read_regular_file(path, MAX_IMAGE_FILE_BYTES)?;
    let decoder = image::codecs::png::PngDecoder::new(std::io::Cursor::new(bytes))
        .map_err(|e| Error::scene(path, format!("cannot decode PNG: {e}")))?;
    let image = image::DynamicImage::from_decoder(decoder)
        .map_err(|e| Error::scene(path, format!("cannot decode PNG: {e}")))?;
    let rgb = image.to_rgb8();
    Ok((rgb.width(), rgb.height(), rgb.into_raw()))
}

/// Reads any image the renderer writes (PNG of 8 or 16 bits, and HDR or EXR where
/// enabled) as RGB `f32`: `[0, 1]` for integer formats, linear values for float ones.
pub fn read_rgb_f32(path: &Path) -> Result<(u32, u32, Vec<f32>), Error> {
    let bytes = crate::scene::read_regular_file(path, MAX_IMAGE_FILE_BYTES)?;
    let image = image::load_from_memory(&bytes)
        .map_err(|e| Error::scene(path, format!("cannot decode image: {e}")))?;
    let rgb = image.to_rgb32f();
    Ok((rgb.width(), rgb.height(), rgb.into_raw()))
}

/// Writes 8-bit RGB bytes as a PNG, atomically.
pub fn write_rgb8_png(path: &Path, width: u32, height: u32, rgb: &[u8]) -> Result<(), Error> {
    write_png_samples(path, width, height, 8, rgb, None)
}
