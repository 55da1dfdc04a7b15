//! Pieces of a frame rendered apart (`--crop`, `--tile I/N`) and put back together
//! (`specula merge`). Every PNG the renderer writes carries, in a `tEXt` chunk named
//! `specula`, the JSON [`TileInfo`]: what was rendered and which part of the frame the
//! file holds, so that merging can check the pieces belong together.

use std::io::Cursor;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::Error;
use crate::image_io::{Image, png_samples, require_png_extension, write_png_samples};
use crate::prepare::{Crop, MAX_PIXELS, PreparedScene};
use crate::scene::read_regular_file;

/// The `tEXt` keyword of the metadata.
pub const TEXT_KEYWORD: &str = "specula";

/// What a PNG holds: the frame it belongs to and its part of it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TileInfo {
    /// FNV-1a hash of everything both renderers read (scene arrays, camera, settings),
    /// the crop excepted: equal for every piece of one frame.
    pub scene_hash: String,
    pub frame_width: u32,
    pub frame_height: u32,
    pub crop: Crop,
    pub srgb: bool,
    pub bit_depth: u8,
    /// `cpu` or `gpu`: the backends agree within the stated bar, not bit for bit, so a
    /// frame is merged from pieces of one backend.
    pub backend: String,
}

/// The hash recorded as [`TileInfo::scene_hash`]: XXH3 (64 bits) over every array the
/// renderers read, each preceded by its length.
pub fn scene_hash(scene: &PreparedScene) -> String {
    let mut h = xxhash_rust::xxh3::Xxh3::new();
    let mut add = |parts: &[&[u8]]| {
        let len: usize = parts.iter().map(|p| p.len()).sum();
        h.update(&(len as u64).to_le_bytes());
        for part in parts {
            h.update(part);
        }
    };
    let texels: Vec<&[u8]> = scene
        .texels
        .iter()
        .map(|t| bytemuck::cast_slice(t))
        .collect();
    add(&[bytemuck::bytes_of(&scene.frame)]);
    add(&[bytemuck::cast_slice(&scene.nodes)]);
    add(&[bytemuck::cast_slice(&scene.triangles)]);
    add(&[bytemuck::cast_slice(&scene.triangle_indices)]);
    add(&[bytemuck::cast_slice(&scene.vertices)]);
    add(&[bytemuck::cast_slice(&scene.vertex_materials)]);
    add(&[bytemuck::cast_slice(&scene.materials)]);
    add(&[bytemuck::cast_slice(&scene.lights)]);
    add(&[bytemuck::cast_slice(&scene.spheres)]);
    add(&[bytemuck::cast_slice(&scene.planes)]);
    add(&[bytemuck::cast_slice(&scene.textures)]);
    add(&texels);
    add(&[bytemuck::cast_slice(&scene.material_maps)]);
    add(&[bytemuck::cast_slice(&scene.texture_slots)]);
    add(&[bytemuck::cast_slice(&scene.vertex_attributes)]);
    add(&[scene.bvh_preset.name().as_bytes()]);
    format!("{:016x}", h.digest())
}

/// Writes `image` as an 8- or 16-bit PNG with `info` in its metadata, atomically.
pub fn write_png(path: &Path, image: &Image, info: &TileInfo) -> Result<(), Error> {
    let samples = png_samples(image, info.srgb, info.bit_depth);
    let text = serde_json::to_string(info).map_err(|e| Error::Parameter(e.to_string()))?;
    write_png_samples(
        path,
        image.width,
        image.height,
        info.bit_depth,
        &samples,
        Some((TEXT_KEYWORD, text)),
    )
}

/// Largest piece file read: the PNG of a [`MAX_PIXELS`] frame at 16 bits holds at most 7
/// bytes a pixel before compression (6 of samples, and a filter byte a row, which a
/// one-pixel-wide frame has for every pixel), and deflate's stored blocks add a few bytes
/// every 64 KiB.
pub const MAX_PIECE_FILE_BYTES: u64 = 8 * MAX_PIXELS;

impl TileInfo {
    /// Bytes a pixel of its samples takes.
    fn bytes_per_pixel(&self) -> usize {
        3 * (self.bit_depth as usize / 8)
    }

    /// Checks the record on its own: a frame the renderer could have rendered, a
    /// non-empty crop inside it, a PNG bit depth. The message speaks of the record.
    fn check(&self) -> Result<(), String> {
        let (w, h) = (self.frame_width, self.frame_height);
        let pixels = w as u64 * h as u64;
        if pixels == 0 || pixels > MAX_PIXELS {
            return Err(format!(
                "its specula metadata gives a {w}x{h} frame; a frame has 1 to {MAX_PIXELS} pixels"
            ));
        }
        let c = self.crop;
        if c.x0 >= c.x1 || c.y0 >= c.y1 || c.x1 > w || c.y1 > h {
            return Err(format!(
                "its specula metadata gives the crop {},{},{},{}, not a non-empty rectangle inside the {w}x{h} frame",
                c.x0, c.y0, c.x1, c.y1
            ));
        }
        if !matches!(self.bit_depth, 8 | 16) {
            return Err(format!(
                "its specula metadata gives bit depth {}; a piece has 8 or 16 bits per channel",
                self.bit_depth
            ));
        }
        Ok(())
    }
}

/// A PNG written by the renderer: its metadata and its raw samples (big-endian for 16
/// bits), row by row.
pub struct Piece {
    pub info: TileInfo,
    pub samples: Vec<u8>,
}

impl Piece {
    /// Checks the record (as [`read_piece`] does) and that the samples are as many as
    /// its crop needs, so that [`merge`] can index them.
    fn check(&self) -> Result<(), String> {
        self.info.check()?;
        let c = self.info.crop;
        let expected = c.width() as u64 * c.height() as u64 * self.info.bytes_per_pixel() as u64;
        if self.samples.len() as u64 != expected {
            return Err(format!(
                "has {} bytes of samples where its crop needs {expected}",
                self.samples.len()
            ));
        }
        Ok(())
    }
}

/// A zeroed buffer of `len` elements, or `None` where the memory cannot be had.
fn try_zeroed<T: Clone + Default>(len: u64) -> Option<Vec<T>> {
    let len = usize::try_from(len).ok()?;
    let mut buffer = Vec::new();
    buffer.try_reserve_exact(len).ok()?;
    buffer.resize(len, T::default());
    Some(buffer)
}

/// Reads a PNG the renderer wrote, with its metadata: a regular file of at most
/// [`MAX_PIECE_FILE_BYTES`], whose record is checked on its own and against the PNG (an
/// RGB image of the record's bit depth and its crop's size) before the samples are
/// decoded.
pub fn read_piece(path: &Path) -> Result<Piece, Error> {
    let bytes = read_regular_file(path, MAX_PIECE_FILE_BYTES)?;
    let fail = |m: String| Error::scene(path, m);
    let mut reader = png::Decoder::new(Cursor::new(bytes))
        .read_info()
        .map_err(|e| fail(format!("cannot decode PNG: {e}")))?;
    let text = reader
        .info()
        .uncompressed_latin1_text
        .iter()
        .find(|t| t.keyword == TEXT_KEYWORD)
        .map(|t| t.text.clone())
        .ok_or_else(|| fail("not a Specula render (no specula metadata)".into()))?;
    let info: TileInfo = serde_json::from_str(&text)
        .map_err(|e| fail(format!("malformed specula metadata: {e}")))?;
    info.check().map_err(fail)?;
    let (color, depth) = reader.output_color_type();
    if color != png::ColorType::Rgb {
        let kind = match color {
            png::ColorType::Grayscale => "grayscale",
            png::ColorType::GrayscaleAlpha => "grayscale and alpha",
            png::ColorType::Indexed => "palette",
            png::ColorType::Rgba => "RGBA",
            png::ColorType::Rgb => "RGB",
        };
        return Err(fail(format!("is a {kind} PNG; a piece is an RGB one")));
    }
    if depth as u8 != info.bit_depth {
        return Err(fail(format!(
            "has {}-bit samples but its specula metadata says {}",
            depth as u8, info.bit_depth
        )));
    }
    let (width, height) = (reader.info().width, reader.info().height);
    let c = info.crop;
    if (width, height) != (c.width(), c.height()) {
        return Err(fail(format!(
            "is {width}x{height} pixels but its crop {},{},{},{} is {}x{}",
            c.x0,
            c.y0,
            c.x1,
            c.y1,
            c.width(),
            c.height()
        )));
    }
    let size = width as u64 * height as u64 * info.bytes_per_pixel() as u64;
    if reader.output_buffer_size().map(|s| s as u64) != Some(size) {
        return Err(fail("its samples are not laid out as RGB rows".into()));
    }
    let mut samples = try_zeroed(size)
        .ok_or_else(|| fail(format!("its {width}x{height} samples do not fit in memory")))?;
    reader
        .next_frame(&mut samples)
        .map_err(|e| fail(format!("cannot decode PNG: {e}")))?;
    Ok(Piece { info, samples })
}

/// Puts pieces of one frame together into `output`, a `.png`. They must come from the
/// same scene, settings, encoding and backend, and cover the frame exactly once.
pub fn merge(pieces: &[(&Path, Piece)], output: &Path) -> Result<(), Error> {
    require_png_extension(output)?;
    let (first_path, first) = pieces
        .first()
        .ok_or_else(|| Error::Parameter("merge needs at least one piece".into()))?;
    for (path, piece) in pieces {
        piece.check().map_err(|m| Error::scene(path, m))?;
    }
    let frame = &first.info;
    let (w, h) = (frame.frame_width as usize, frame.frame_height as usize);
    let bytes_per_pixel = frame.bytes_per_pixel();
    // At most MAX_PIXELS pixels of 6 bytes, checked above: no product overflows.
    let pixels = frame.frame_width as u64 * frame.frame_height as u64;
    let out_of_memory = || {
        Error::scene(
            output,
            format!(
                "the {w}x{h} frame needs {} of memory to merge, more than can be had",
                crate::units::human_bytes(pixels * (bytes_per_pixel as u64 + 1))
            ),
        )
    };
    // Pieces whose areas add up to less than the frame leave some of it uncovered: said
    // before the frame's buffers are allocated, which a record may make huge.
    let area: u64 = pieces
        .iter()
        .map(|(_, p)| p.info.crop.width() as u64 * p.info.crop.height() as u64)
        .sum();
    if area < pixels {
        return Err(Error::Parameter(format!(
            "the pieces cover {area} pixels and leave the rest of the {w}x{h} frame's {pixels} uncovered"
        )));
    }
    let mut merged: Vec<u8> =
        try_zeroed(pixels * bytes_per_pixel as u64).ok_or_else(out_of_memory)?;
    let mut covered: Vec<bool> = try_zeroed(pixels).ok_or_else(out_of_memory)?;
    for (path, piece) in pieces {
        let info = &piece.info;
        let same = info.scene_hash == frame.scene_hash
            && (info.frame_width, info.frame_height) == (frame.frame_width, frame.frame_height)
            && info.srgb == frame.srgb
            && info.bit_depth == frame.bit_depth
            && info.backend == frame.backend;
        if !same {
            return Err(Error::scene(
                path,
                format!(
                    "does not belong with {}: scene, size, settings or backend differ",
                    first_path.display()
                ),
            ));
        }
        let c = info.crop;
        let row_bytes = c.width() as usize * bytes_per_pixel;
        for (row, y) in (c.y0..c.y1).enumerate() {
            for x in c.x0..c.x1 {
                let i = y as usize * w + x as usize;
                if std::mem::replace(&mut covered[i], true) {
                    return Err(Error::scene(
                        path,
                        format!("overlaps another piece at pixel ({x}, {y})"),
                    ));
                }
            }
            let from = &piece.samples[row * row_bytes..(row + 1) * row_bytes];
            let start = (y as usize * w + c.x0 as usize) * bytes_per_pixel;
            merged[start..start + row_bytes].copy_from_slice(from);
        }
    }
    if let Some(i) = covered.iter().position(|c| !c) {
        return Err(Error::Parameter(format!(
            "the pieces leave pixel ({}, {}) of the {w}x{h} frame uncovered",
            i % w,
            i / w
        )));
    }
    let info = TileInfo {
        crop: Crop {
            x0: 0,
            y0: 0,
            x1: frame.frame_width,
            y1: frame.frame_height,
        },
        ..frame.clone()
    };
    let text = serde_json::to_string(&info).map_err(|e| Error::Parameter(e.to_string()))?;
    write_png_samples(
        output,
        frame.frame_width,
        frame.frame_height,
        frame.bit_depth,
        &merged,
        Some((TEXT_KEYWORD, text)),
    )
}
