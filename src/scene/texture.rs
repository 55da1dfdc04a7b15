//! Textures as the loaders decode them: 32 bits a texel, in the encoding the image's use
//! calls for, decoded to linear RGBA where a renderer samples them.

use std::path::Path;
use std::sync::Arc;

use glam::Vec4;

use super::LoadOptions;
use super::resources::{self, Resources};
use crate::error::Error;

/// Largest texture side, in texels: what Vulkan devices commonly allow for a 2D image.
pub const MAX_TEXTURE_SIDE: u32 = 16384;

/// How texture coordinates outside [0, 1] wrap (glTF's sampler modes, GL's names).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Wrap {
    #[default]
    Repeat,
    ClampToEdge,
    MirroredRepeat,
}

/// How a texture is filtered between texels (glTF's `magFilter`, GL's names). Mipmaps
/// are not made: minification filters by their base level (`NEAREST_MIPMAP_*` as
/// nearest, `LINEAR_MIPMAP_*` as linear).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Filter {
    /// GL_NEAREST: the texel under the coordinate.
    Nearest,
    /// GL_LINEAR: bilinear between the four nearest texel centres.
    #[default]
    Linear,
}

/// How a texture's 32-bit texels encode their values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub enum TexelEncoding {
    /// RGBA, 8 bits each, the colour sRGB-encoded (colour textures: glTF's base colour
    /// and emissive, a TOML `texture`, MTL's `map_Kd`); alpha is linear.
    #[default]
    Srgb8,
    /// RGBA, 8 bits each, linear (data: normal, metallic-roughness and occlusion maps).
    Linear8,
    /// Radiance's RGBE: three 8-bit mantissas sharing an 8-bit exponent, in bytes
    /// R, G, B, E from the lowest; alpha is 1 (high dynamic range environments).
    Rgbe,
}

/// A texture, row-major from the top-left texel (the glTF UV convention: v = 0 is the
/// top row). Each texel is 32 bits, R in the lowest byte, in the texture's `encoding`.
/// The texels are shared, not copied, with the scene prepared for rendering.
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    pub name: String,
    pub width: u32,
    pub height: u32,
    pub texels: Arc<[u32]>,
    pub encoding: TexelEncoding,
    pub wrap_s: Wrap,
    pub wrap_t: Wrap,
    pub filter: Filter,
}

/// How a texture is read: its wrap modes and filter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct Sampler {
    pub wrap_s: Wrap,
    pub wrap_t: Wrap,
    pub filter: Filter,
}

impl Sampler {
    /// An equirectangular environment's: around in u, clamped at the poles in v.
    pub const ENVIRONMENT: Sampler = Sampler {
        wrap_s: Wrap::Repeat,
        wrap_t: Wrap::ClampToEdge,
        filter: Filter::Linear,
    };
}

/// Why a texture image did not become a texture.
pub(crate) enum TextureError {
    /// Its bytes are not an image the decoder reads.
    Undecodable(String),
    /// The image it declares is larger than a texture may be, or than memory allows.
    TooLarge(String),
}

/// sRGB's transfer function, inverted: an encoded value in [0, 1] to linear (IEC
/// 61966-2-1). Both backends decode each texel with it before filtering, as GL's sRGB
/// textures do.
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

impl Texture {
    /// Loads a PNG, JPEG, Radiance HDR or OpenEXR file. `source` is the scene file naming
    /// it, and `resources` what that scene may read.
    pub(crate) fn load(
        source: &Path,
        path: &Path,
        resources: &Resources,
        sampler: Sampler,
        encoding: TexelEncoding,
    ) -> Result<Texture, Error> {
        let bytes = resources.read(source, path, resources::MAX_IMAGE_FILE_BYTES)?;
        let name = path.display().to_string();
        Texture::decode_within(&bytes, &name, sampler, encoding, resources).map_err(|e| {
            let (TextureError::Undecodable(m) | TextureError::TooLarge(m)) = e;
            Error::scene(source, format!("\"{name}\": {m}"))
        })
    }

    /// Decodes an encoded image into a texture of the given encoding: 8-bit images keep
    /// their bytes (`Srgb8` or `Linear8`), floating-point ones (HDR, EXR) become RGBE
    /// whatever `encoding` says.
    pub fn decode(
        bytes: &[u8],
        name: &str,
        sampler: Sampler,
        encoding: TexelEncoding,
    ) -> Result<Texture, String> {
        let unlimited = Resources::for_folder(Path::new("."), &LoadOptions::default())
            .map_err(|e| e.to_string())?;
        Texture::decode_within(bytes, name, sampler, encoding, &unlimited).map_err(|e| {
            let (TextureError::Undecodable(m) | TextureError::TooLarge(m)) = e;
            m
        })
    }

    /// Decodes as [`Texture::decode`] does, once the memory its size declares is claimed
    /// from `resources`.
    pub(crate) fn decode_within(
        bytes: &[u8],
        name: &str,
        sampler: Sampler,
        encoding: TexelEncoding,
        resources: &Resources,
    ) -> Result<Texture, TextureError> {
        Texture::claim(bytes, resources)?;
        Texture::decode_claimed(bytes, name, sampler, encoding)
    }

    /// Claims from `resources` the memory the image in `bytes` declares it needs, before
    /// it is decoded: a small file may declare a huge image.
    pub(crate) fn claim(bytes: &[u8], resources: &Resources) -> Result<(), TextureError> {
        let (width, height) = image_reader(bytes)
            .map_err(TextureError::Undecodable)?
            .into_dimensions()
            .map_err(|e| TextureError::Undecodable(format!("cannot decode texture image: {e}")))?;
        if width > MAX_TEXTURE_SIDE || height > MAX_TEXTURE_SIDE {
            return Err(TextureError::TooLarge(format!(
                "texture image is {width}x{height}, larger than {MAX_TEXTURE_SIDE} on a side"
            )));
        }
        resources
            .claim(
                width as u64 * height as u64 * resources::LOADED_BYTES_PER_TEXEL,
                || format!("decoding the {width}x{height} texture image"),
            )
            .map_err(TextureError::TooLarge)
    }

    /// Decodes an image whose memory [`Texture::claim`] claimed (this may run on any
    /// thread).
    pub(crate) fn decode_claimed(
        bytes: &[u8],
        name: &str,
        sampler: Sampler,
        encoding: TexelEncoding,
    ) -> Result<Texture, TextureError> {
        let undecodable = TextureError::Undecodable;
        let reader = || image_reader(bytes);
        let mut limits = image::Limits::default();
        limits.max_image_width = Some(MAX_TEXTURE_SIDE);
        limits.max_image_height = Some(MAX_TEXTURE_SIDE);
        let mut reader = reader().map_err(undecodable)?;
        reader.limits(limits);
        let image = reader
            .decode()
            .map_err(|e| undecodable(format!("cannot decode texture image: {e}")))?;
        let (width, height) = (image.width(), image.height());
        if width == 0 || height == 0 {
            return Err(undecodable("texture image is empty".into()));
        }
        let floating = matches!(
            image.color(),
            image::ColorType::Rgb32F | image::ColorType::Rgba32F
        );
        let encoding = match (floating, encoding) {
            (true, _) => TexelEncoding::Rgbe,
            (false, TexelEncoding::Rgbe) => TexelEncoding::Srgb8,
            (false, encoding) => encoding,
        };
        // Straight into 32-bit texels, without an RGBA copy of an RGB image between.
        let texels: Arc<[u32]> = match image {
            image::DynamicImage::ImageRgb8(rgb) => rgb
                .pixels()
                .map(|p| u32::from_le_bytes([p[0], p[1], p[2], 255]))
                .collect(),
            image::DynamicImage::ImageRgba8(rgba) => {
                rgba.pixels().map(|p| u32::from_le_bytes(p.0)).collect()
            }
            image if floating => image
                .into_rgb32f()
                .pixels()
                .map(|p| rgbe_encode(p.0))
                .collect(),
            image => image
                .into_rgba8()
                .pixels()
                .map(|p| u32::from_le_bytes(p.0))
                .collect(),
        };
        Ok(Texture {
            name: name.to_string(),
            width,
            height,
            texels,
            encoding,
            wrap_s: sampler.wrap_s,
            wrap_t: sampler.wrap_t,
            filter: sampler.filter,
        })
    }

    /// Texel `(i, j)` (column, row from the top) as linear RGBA.
    pub fn texel(&self, i: u32, j: u32) -> Vec4 {
        decode_texel(self.texels[(j * self.width + i) as usize], self.encoding)
    }
}

fn image_reader(bytes: &[u8]) -> Result<image::ImageReader<std::io::Cursor<&[u8]>>, String> {
    image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| format!("cannot read texture image: {e}"))
}

/// Linear RGB in RGBE, the mantissas truncated as Radiance writes them (its readers add
/// half a step back); negative and non-finite values become 0.
pub fn rgbe_encode(rgb: [f32; 3]) -> u32 {
    let rgb = rgb.map(|c| if c.is_finite() && c > 0.0 { c } else { 0.0 });
    let largest = rgb[0].max(rgb[1]).max(rgb[2]);
    if largest < 1e-32 {
        return 0;
    }
    // largest = m · 2^e with m in [0.5, 1).
    let e = largest.log2().floor() as i32 + 1;
    let e = e.clamp(-128, 127);
    let scale = 256.0 / 2f32.powi(e);
    let m = rgb.map(|c| ((c * scale) as u32).min(255));
    m[0] | (m[1] << 8) | (m[2] << 16) | (((e + 128) as u32) << 24)
}

/// [`srgb_to_linear`] of every 8-bit value `k / 255`.
static SRGB8_TO_LINEAR: std::sync::LazyLock<[f32; 256]> =
    std::sync::LazyLock::new(|| std::array::from_fn(|k| srgb_to_linear(k as f32 / 255.0)));

/// One 32-bit texel as linear RGBA. Mirrors `decode_texel` in `shaders/texture.glsl`
/// (which computes the sRGB curve where this looks it up: the two may differ by an ulp
/// of `pow`).
pub fn decode_texel(word: u32, encoding: TexelEncoding) -> Vec4 {
    let byte = |k: u32| ((word >> (8 * k)) & 0xff) as f32;
    match encoding {
        TexelEncoding::Srgb8 => {
            let lut = &*SRGB8_TO_LINEAR;
            let srgb = |k: u32| lut[((word >> (8 * k)) & 0xff) as usize];
            Vec4::new(srgb(0), srgb(1), srgb(2), byte(3) / 255.0)
        }
        TexelEncoding::Linear8 => Vec4::new(byte(0), byte(1), byte(2), byte(3)) * (1.0 / 255.0),
        TexelEncoding::Rgbe => {
            let e = word >> 24;
            if e == 0 {
                return Vec4::new(0.0, 0.0, 0.0, 1.0);
            }
            // Mantissa m in [0, 255] stands for (m + 0.5) / 256 · 2^(e − 128).
            let scale = 2f32.powi(e as i32 - 136);
            Vec4::new(
                (byte(0) + 0.5) * scale,
                (byte(1) + 0.5) * scale,
                (byte(2) + 0.5) * scale,
                1.0,
            )
        }
    }
}
