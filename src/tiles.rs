//! Pieces of a frame rendered apart (`--crop`, `--tile I/N`) and put back together
//! (`specula merge`). Every PNG the renderer writes carries, in a `tEXt` chunk named
//! `specula`, the JSON [`TileInfo`]: what was rendered and which part of the frame the
//! file holds, so that merging can check the pieces belong together.

use std::io::Cursor;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::Error;
use crate::image_io::{Image, png_samples, write_png_samples};
use crate::prepare::{Crop, PreparedScene};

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

/// 64-bit FNV-1a.
fn fnv1a(hash: u64, bytes: &[u8]) -> u64 {
    bytes.iter().fold(hash, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The hash recorded as [`TileInfo::scene_hash`].
pub fn scene_hash(scene: &PreparedScene) -> String {
    let mut h = 0xcbf2_9ce4_8422_2325;
    let arrays: [&[u8]; 13] = [
        bytemuck::bytes_of(&scene.frame),
        bytemuck::cast_slice(&scene.nodes),
        bytemuck::cast_slice(&scene.triangles),
        bytemuck::cast_slice(&scene.triangle_indices),
        bytemuck::cast_slice(&scene.vertices),
        bytemuck::cast_slice(&scene.vertex_materials),
        bytemuck::cast_slice(&scene.materials),
        bytemuck::cast_slice(&scene.lights),
        bytemuck::cast_slice(&scene.spheres),
        bytemuck::cast_slice(&scene.planes),
        bytemuck::cast_slice(&scene.textures),
        bytemuck::cast_slice(&scene.texels),
        scene.bvh_preset.name().as_bytes(),
    ];
    for bytes in arrays {
        h = fnv1a(h, &(bytes.len() as u64).to_le_bytes());
        h = fnv1a(h, bytes);
    }
    format!("{h:016x}")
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

/// A PNG written by the renderer: its metadata and its raw samples (big-endian for 16
/// bits), row by row.
pub struct Piece {
    pub info: TileInfo,
    pub samples: Vec<u8>,
}

/// Reads a PNG the renderer wrote, with its metadata.
pub fn read_piece(path: &Path) -> Result<Piece, Error> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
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
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| fail("image too large".into()))?;
    let mut samples = vec![0; size];
    let frame = reader
        .next_frame(&mut samples)
        .map_err(|e| fail(format!("cannot decode PNG: {e}")))?;
    if frame.width != info.crop.width() || frame.height != info.crop.height() {
        return Err(fail("its size does not match its crop".into()));
    }
    samples.truncate(frame.buffer_size());
    Ok(Piece { info, samples })
}

/// Puts pieces of one frame together into `output`. They must come from the same scene,
/// settings, encoding and backend, and cover the frame exactly once.
pub fn merge(pieces: &[(&Path, Piece)], output: &Path) -> Result<(), Error> {
    let (first_path, first) = pieces
        .first()
        .ok_or_else(|| Error::Parameter("merge needs at least one piece".into()))?;
    let frame = &first.info;
    let (w, h) = (frame.frame_width as usize, frame.frame_height as usize);
    let bytes_per_pixel = 3 * (frame.bit_depth as usize / 8);
    let mut merged = vec![0u8; w * h * bytes_per_pixel];
    let mut covered = vec![false; w * h];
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
