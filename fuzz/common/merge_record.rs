//! The `merge_record` fuzz target's input and what it does with it, shared with the
//! corpus replay in tests/it/fuzz_regressions.rs (both include this file with `#[path]`).
//!
//! The input describes one or two PNG files, each of any colour type, bit depth and size
//! (at most 64×64 pixels), carrying in a `tEXt` chunk a `specula` record: a
//! [`specula::tiles::TileInfo`] whose fields are either consistent with the PNG and with
//! the other piece (so that the pieces can merge), a small offset from that, or any value,
//! optionally with one JSON field replaced or removed, or any text at all. The files are
//! read with [`specula::tiles::read_piece`] and what reads is merged with
//! [`specula::tiles::merge`]. Errors are fine; a panic or an abort is a bug, and so is a
//! merged frame that does not read back as a piece.

use std::path::{Path, PathBuf};

use arbitrary::{Arbitrary, Unstructured};
use serde_json::{Value, json};
use specula::tiles::{TileInfo, merge, read_piece};

/// Largest side of a PNG the target writes; the record's numbers are not bounded.
const MAX_SIDE: u32 = 64;

/// The hash consistent records carry.
const SCENE_HASH: &str = "0123456789abcdef";

/// A number of the record: the value consistent with the pieces, a small step from it,
/// or any value.
#[derive(Arbitrary, Debug, Clone, Copy)]
pub enum Number {
    Consistent,
    Offset(i8),
    Value(u32),
}

impl Number {
    fn resolve(self, consistent: u32) -> u32 {
        match self {
            Number::Consistent => consistent,
            Number::Offset(step) => consistent.wrapping_add_signed(i32::from(step)),
            Number::Value(value) => value,
        }
    }
}

/// A text of the record: the consistent one or any.
#[derive(Arbitrary, Debug)]
pub enum Text {
    Consistent,
    Value(String),
}

impl Text {
    fn resolve(&self, consistent: &str) -> String {
        match self {
            Text::Consistent => consistent.to_owned(),
            Text::Value(text) => text.clone(),
        }
    }
}

/// How the record is written into the chunk.
#[derive(Arbitrary, Debug)]
pub enum Form {
    /// The record as serde_json writes it.
    Record,
    /// The record with the field `FIELDS[field]` set to `VALUES[value]` (modulo their
    /// lengths); `crop.x0` and the like reach into the crop.
    Replaced { field: u8, value: u8 },
    /// The record without the field `FIELDS[field]`.
    Removed { field: u8 },
    /// Any text instead of a record.
    Raw(String),
}

const FIELDS: &[&str] = &[
    "scene_hash",
    "frame_width",
    "frame_height",
    "crop",
    "crop.x0",
    "crop.y0",
    "crop.x1",
    "crop.y1",
    "srgb",
    "bit_depth",
    "backend",
    "unknown",
];

fn values() -> [Value; 16] {
    [
        json!(-1),
        json!(0),
        json!(1),
        json!(255),
        json!(256),
        json!(1u64 << 32),
        json!(u64::MAX),
        json!(1.5),
        json!(1e300),
        json!("8"),
        json!(null),
        json!(true),
        json!([]),
        json!({}),
        json!({"x0": 0, "y0": 0, "x1": 1, "y1": 1}),
        json!("a".repeat(1 << 12)),
    ]
}

/// The `specula` record of a piece.
#[derive(Arbitrary, Debug)]
pub struct Record {
    scene_hash: Text,
    frame_width: Number,
    frame_height: Number,
    crop: [Number; 4],
    srgb: bool,
    bit_depth: Number,
    backend: Text,
    form: Form,
}

/// The keyword of the record's `tEXt` chunk.
#[derive(Arbitrary, Debug)]
pub enum Keyword {
    Specula,
    /// No record at all.
    Missing,
    Other(String),
}

/// One PNG file.
#[derive(Arbitrary, Debug)]
pub struct PieceFile {
    /// Index into the colour types, then into that type's bit depths (modulo their counts).
    color: u8,
    depth: u8,
    /// Sides, from 1 to [`MAX_SIDE`].
    width: u8,
    height: u8,
    /// Seed of the sample bytes.
    fill: u8,
    /// A `tRNS` chunk, which a decoder that expands may turn RGB into RGBA.
    transparency: bool,
    keyword: Keyword,
    record: Record,
    /// The record after the image data, where a reader that stops at the first `IDAT`
    /// does not see it.
    record_after_image: bool,
    /// Keeps only the first `n % length` bytes of the file.
    truncate: Option<u16>,
}

#[derive(Arbitrary, Debug)]
pub struct Input {
    first: PieceFile,
    second: Option<PieceFile>,
    /// Hands the first piece to merge a second time.
    first_twice: bool,
    /// Names the output `merged.png` rather than `merged.jpg`.
    png_output: bool,
}

impl Input {
    /// The input libFuzzer's bytes stand for, or `None` where they decode to none.
    pub fn decode(data: &[u8]) -> Option<Input> {
        Input::arbitrary_take_rest(Unstructured::new(data)).ok()
    }
}

/// The PNG's colour type, bit depth, sides and samples per pixel.
struct Layout {
    color: png::ColorType,
    depth: png::BitDepth,
    width: u32,
    height: u32,
    channels: usize,
}

impl PieceFile {
    fn layout(&self) -> Layout {
        use png::BitDepth::{Eight, Four, One, Sixteen, Two};
        use png::ColorType::{Grayscale, GrayscaleAlpha, Indexed, Rgb, Rgba};
        let (color, depths, channels): (_, &[png::BitDepth], usize) = match self.color % 5 {
            0 => (Rgb, &[Eight, Sixteen], 3),
            1 => (Rgba, &[Eight, Sixteen], 4),
            2 => (Grayscale, &[One, Two, Four, Eight, Sixteen], 1),
            3 => (GrayscaleAlpha, &[Eight, Sixteen], 2),
            _ => (Indexed, &[One, Two, Four, Eight], 1),
        };
        Layout {
            color,
            depth: depths[self.depth as usize % depths.len()],
            width: 1 + u32::from(self.width) % MAX_SIDE,
            height: 1 + u32::from(self.height) % MAX_SIDE,
            channels,
        }
    }

    /// The record's text, its consistent values those of a piece at rows `y0..` of a
    /// frame `frame_width` × `frame_height`.
    fn record_text(&self, y0: u32, frame_width: u32, frame_height: u32) -> String {
        let layout = self.layout();
        let r = &self.record;
        let consistent_depth = if layout.depth == png::BitDepth::Sixteen {
            16
        } else {
            8
        };
        let info = TileInfo {
            scene_hash: r.scene_hash.resolve(SCENE_HASH),
            frame_width: r.frame_width.resolve(frame_width),
            frame_height: r.frame_height.resolve(frame_height),
            crop: specula::Crop {
                x0: r.crop[0].resolve(0),
                y0: r.crop[1].resolve(y0),
                x1: r.crop[2].resolve(layout.width),
                y1: r.crop[3].resolve(y0 + layout.height),
            },
            srgb: r.srgb,
            bit_depth: r.bit_depth.resolve(consistent_depth) as u8,
            backend: r.backend.resolve("cpu"),
        };
        let Ok(mut record) = serde_json::to_value(&info) else {
            return String::new();
        };
        match &r.form {
            Form::Record => {}
            Form::Replaced { field, value } => {
                let values = values();
                let value = values[*value as usize % values.len()].clone();
                if let Some(place) = field_mut(&mut record, FIELDS[*field as usize % FIELDS.len()])
                {
                    *place = value;
                }
            }
            Form::Removed { field } => {
                let name = FIELDS[*field as usize % FIELDS.len()];
                let (parent, key) = match name.split_once('.') {
                    Some((parent, key)) => (record.get_mut(parent), key),
                    None => (Some(&mut record), name),
                };
                if let Some(Value::Object(object)) = parent {
                    object.remove(key);
                }
            }
            Form::Raw(text) => return text.clone(),
        }
        record.to_string()
    }

    /// The PNG file, or `None` where the encoder refuses it.
    fn png(&self, y0: u32, frame_width: u32, frame_height: u32) -> Option<Vec<u8>> {
        let layout = self.layout();
        let bits = layout.depth as usize * layout.channels;
        let row_bytes = (layout.width as usize * bits).div_ceil(8);
        let samples: Vec<u8> = (0..row_bytes * layout.height as usize)
            .map(|i| (i as u8).wrapping_mul(31).wrapping_add(self.fill))
            .collect();
        let mut file = Vec::new();
        let mut encoder = png::Encoder::new(&mut file, layout.width, layout.height);
        encoder.set_color(layout.color);
        encoder.set_depth(layout.depth);
        let entries = 1usize << (layout.depth as usize).min(8);
        if layout.color == png::ColorType::Indexed {
            encoder.set_palette((0..entries * 3).map(|i| i as u8).collect::<Vec<u8>>());
        }
        if self.transparency {
            match layout.color {
                png::ColorType::Rgb => encoder.set_trns(vec![0, self.fill, 0, 0, 0, 0]),
                png::ColorType::Grayscale => encoder.set_trns(vec![0, self.fill]),
                png::ColorType::Indexed => encoder.set_trns(vec![self.fill; entries]),
                _ => {}
            }
        }
        let mut writer = encoder.write_header().ok()?;
        let mut chunk = match &self.keyword {
            Keyword::Specula => specula::tiles::TEXT_KEYWORD.as_bytes().to_vec(),
            Keyword::Missing => Vec::new(),
            Keyword::Other(keyword) => keyword.as_bytes().to_vec(),
        };
        chunk.push(0);
        chunk.extend_from_slice(self.record_text(y0, frame_width, frame_height).as_bytes());
        let text = (!matches!(self.keyword, Keyword::Missing)).then_some(chunk);
        if let Some(text) = text.as_ref().filter(|_| !self.record_after_image) {
            writer.write_chunk(png::chunk::tEXt, text).ok()?;
        }
        writer.write_image_data(&samples).ok()?;
        if let Some(text) = text.as_ref().filter(|_| self.record_after_image) {
            writer.write_chunk(png::chunk::tEXt, text).ok()?;
        }
        writer.finish().ok()?;
        if let Some(n) = self.truncate {
            file.truncate(n as usize % file.len());
        }
        Some(file)
    }
}

/// The field `name` (`crop.x0` for one of the crop's) of the record.
fn field_mut<'a>(record: &'a mut Value, name: &str) -> Option<&'a mut Value> {
    match name.split_once('.') {
        Some((parent, key)) => record.get_mut(parent)?.get_mut(key),
        None => record
            .as_object_mut()
            .map(|o| o.entry(name).or_insert(Value::Null)),
    }
}

/// This process's folder for the target's files.
fn scratch_dir() -> PathBuf {
    std::env::temp_dir().join(format!("specula-fuzz-merge-record-{}", std::process::id()))
}

/// What the target does with libFuzzer's bytes: `Ok` where the pieces merged (and the
/// merged frame read back whole), the first error otherwise (the fuzzer only looks for
/// panics; the corpus replay checks that seeds still reach what they were made for).
pub fn run(data: &[u8]) -> Result<(), String> {
    let input = Input::decode(data).ok_or("the bytes decode to no input")?;
    let dir = scratch_dir();
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
    // Consistent records stack the pieces: the first on top, as wide as the frame.
    let files: Vec<&PieceFile> = std::iter::once(&input.first)
        .chain(input.second.as_ref())
        .collect();
    let frame_width = input.first.layout().width;
    let frame_height: u32 = files.iter().map(|f| f.layout().height).sum();
    let mut paths = Vec::new();
    let mut pieces = Vec::new();
    let mut first_error = None;
    let mut y0 = 0;
    for (i, file) in files.iter().enumerate() {
        let path = dir.join(format!("piece{i}.png"));
        let bytes = file
            .png(y0, frame_width, frame_height)
            .ok_or("the PNG encoder refuses the piece")?;
        y0 += file.layout().height;
        std::fs::write(&path, bytes).map_err(|e| e.to_string())?;
        match read_piece(&path) {
            Ok(piece) => {
                paths.push(path);
                pieces.push(piece);
            }
            Err(e) => {
                first_error.get_or_insert(e.to_string());
            }
        }
    }
    if input.first_twice && !pieces.is_empty() {
        let piece = read_piece(&paths[0]).map_err(|e| e.to_string())?;
        paths.push(paths[0].clone());
        pieces.push(piece);
    }
    // What read is merged, even where another piece did not read: an error there is fine.
    if pieces.is_empty() {
        return Err(first_error.unwrap_or_default());
    }
    let output = dir.join(if input.png_output {
        "merged.png"
    } else {
        "merged.jpg"
    });
    let pieces: Vec<(&Path, _)> = paths.iter().map(PathBuf::as_path).zip(pieces).collect();
    merge(&pieces, &output).map_err(|e| e.to_string())?;
    let whole = read_piece(&output)
        .unwrap_or_else(|e| panic!("the merged frame does not read back as a piece: {e}"));
    let info = &pieces[0].1.info;
    assert_eq!(
        (whole.info.crop.width(), whole.info.crop.height()),
        (info.frame_width, info.frame_height),
        "the merged frame is not the whole frame"
    );
    first_error.map_or(Ok(()), Err)
}
