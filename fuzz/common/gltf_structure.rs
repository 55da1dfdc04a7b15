//! The `gltf_structure` fuzz target's input and what it does with it, shared with the
//! corpus replay in tests/it/fuzz_regressions.rs (both include this file with `#[path]`),
//! so that a corpus file means the same edits in both.
//!
//! The input is a valid glTF document and a list of edits, decoded with `arbitrary`:
//! fields named by JSON paths that the loader and its validator read, set to hostile
//! values, and array elements pushed or removed. The edited document (with its buffer
//! beside it) must load or fail with an error, and a scene that loads must prepare and
//! render, tiny, on the CPU. Any panic is a bug.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use arbitrary::{Arbitrary, Unstructured};
use serde_json::{Value, json};

/// Most edits applied to one document: enough to build a new accessor, view and buffer.
const MAX_EDITS: usize = 24;

/// Every place an edit can reach. `*` is an array index taken from the edit (modulo the
/// array's length plus one, the extra one appending an element); missing objects and
/// arrays on the way are created.
const PATHS: &[&str] = &[
    "accessors",
    "accessors/*",
    "accessors/*/bufferView",
    "accessors/*/byteOffset",
    "accessors/*/componentType",
    "accessors/*/normalized",
    "accessors/*/count",
    "accessors/*/type",
    "accessors/*/min",
    "accessors/*/max",
    "accessors/*/sparse",
    "accessors/*/sparse/count",
    "accessors/*/sparse/indices/bufferView",
    "accessors/*/sparse/indices/byteOffset",
    "accessors/*/sparse/indices/componentType",
    "accessors/*/sparse/values/bufferView",
    "accessors/*/sparse/values/byteOffset",
    "bufferViews",
    "bufferViews/*",
    "bufferViews/*/buffer",
    "bufferViews/*/byteOffset",
    "bufferViews/*/byteLength",
    "bufferViews/*/byteStride",
    "bufferViews/*/target",
    "buffers",
    "buffers/*",
    "buffers/*/byteLength",
    "buffers/*/uri",
    "meshes",
    "meshes/*",
    "meshes/*/primitives",
    "meshes/*/primitives/*",
    "meshes/*/primitives/*/attributes",
    "meshes/*/primitives/*/attributes/POSITION",
    "meshes/*/primitives/*/attributes/NORMAL",
    "meshes/*/primitives/*/attributes/TEXCOORD_0",
    "meshes/*/primitives/*/attributes/TEXCOORD_1",
    "meshes/*/primitives/*/attributes/COLOR_0",
    "meshes/*/primitives/*/indices",
    "meshes/*/primitives/*/mode",
    "meshes/*/primitives/*/material",
    "meshes/*/primitives/*/targets",
    "meshes/*/primitives/*/targets/*/POSITION",
    "meshes/*/weights",
    "nodes",
    "nodes/*",
    "nodes/*/children",
    "nodes/*/children/*",
    "nodes/*/mesh",
    "nodes/*/camera",
    "nodes/*/matrix",
    "nodes/*/matrix/*",
    "nodes/*/translation",
    "nodes/*/rotation",
    "nodes/*/scale",
    "nodes/*/weights",
    "nodes/*/extensions",
    "nodes/*/extensions/KHR_lights_punctual",
    "nodes/*/extensions/KHR_lights_punctual/light",
    "scene",
    "scenes",
    "scenes/*",
    "scenes/*/nodes",
    "scenes/*/nodes/*",
    "cameras",
    "cameras/*",
    "cameras/*/type",
    "cameras/*/perspective",
    "cameras/*/perspective/yfov",
    "cameras/*/perspective/aspectRatio",
    "cameras/*/perspective/znear",
    "cameras/*/perspective/zfar",
    "cameras/*/orthographic",
    "cameras/*/orthographic/xmag",
    "cameras/*/orthographic/ymag",
    "cameras/*/orthographic/znear",
    "cameras/*/orthographic/zfar",
    "extensions",
    "extensions/KHR_lights_punctual",
    "extensions/KHR_lights_punctual/lights",
    "extensions/KHR_lights_punctual/lights/*",
    "extensions/KHR_lights_punctual/lights/*/type",
    "extensions/KHR_lights_punctual/lights/*/color",
    "extensions/KHR_lights_punctual/lights/*/intensity",
    "extensions/KHR_lights_punctual/lights/*/range",
    "extensions/KHR_lights_punctual/lights/*/spot",
    "extensions/KHR_lights_punctual/lights/*/spot/innerConeAngle",
    "extensions/KHR_lights_punctual/lights/*/spot/outerConeAngle",
    "materials",
    "materials/*",
    "materials/*/pbrMetallicRoughness",
    "materials/*/pbrMetallicRoughness/baseColorFactor",
    "materials/*/pbrMetallicRoughness/baseColorTexture",
    "materials/*/pbrMetallicRoughness/baseColorTexture/index",
    "materials/*/pbrMetallicRoughness/baseColorTexture/texCoord",
    "materials/*/pbrMetallicRoughness/metallicFactor",
    "materials/*/pbrMetallicRoughness/roughnessFactor",
    "materials/*/emissiveFactor",
    "materials/*/alphaMode",
    "materials/*/doubleSided",
    "materials/*/extensions/KHR_materials_ior/ior",
    "materials/*/extensions/KHR_materials_transmission/transmissionFactor",
    "textures",
    "textures/*",
    "textures/*/source",
    "textures/*/sampler",
    "images",
    "images/*",
    "images/*/uri",
    "images/*/bufferView",
    "images/*/mimeType",
    "samplers",
    "samplers/*",
    "samplers/*/wrapS",
    "samplers/*/wrapT",
    "samplers/*/magFilter",
    "samplers/*/minFilter",
    "asset",
    "asset/version",
    "asset/minVersion",
    "extensionsUsed",
    "extensionsUsed/*",
    "extensionsRequired",
    "extensionsRequired/*",
];

/// A 2×2 RGB PNG.
const PNG_DATA_URI: &str = "data:image/png;base64,iVBORw0KGgoAAAANSUhEUgAAAAIAAAACCAIAAAD91JpzAAAAEklEQVR4nGP4z8DAAMIM/0EAACboBvoSQF/MAAAAAElFTkSuQmCC";
/// A PNG whose header claims 100000×100000 pixels, with one byte of image data.
const HUGE_PNG_DATA_URI: &str = "data:image/png;base64,iVBORw0KGgoAAAANSUhEUgABhqAAAYagCAIAAAAnMJyfAAAACUlEQVR4nGMAAAABAAFe/335AAAAAElFTkSuQmCC";

/// The hostile values an edit may write: edges of the integer types, floats that do not
/// fit an `f32`, text where numbers go, paths out of the scene's folder, enumerants of
/// the right and the wrong field, arrays of the wrong length, whole objects.
fn dictionary() -> Vec<Value> {
    vec![
        json!(0),
        json!(1),
        json!(-1),
        json!(2),
        json!(3),
        json!(4),
        json!(36),
        json!(255),
        json!(65535),
        json!(1u64 << 31),
        json!((1u64 << 31) - 1),
        json!(1u64 << 32),
        json!((1u64 << 32) - 1),
        json!(1u64 << 62),
        json!(1u64 << 63),
        json!(u64::MAX),
        json!(i64::MIN),
        json!(1e39),
        json!(-1e39),
        json!(f64::MAX),
        json!(1e-45),
        json!(0.5),
        json!(-0.0),
        json!(1.0001),
        json!("NaN"),
        json!("inf"),
        json!(""),
        json!("a".repeat(1 << 16)),
        json!("../x"),
        json!("/etc/passwd"),
        json!("file:///etc/passwd"),
        json!("%2e%2e/x"),
        json!("tri.bin"),
        json!("Box0.bin"),
        json!("."),
        json!("data:;base64,AAAA"),
        json!("data:application/octet-stream;base64,"),
        json!("data:application/octet-stream;base64,AAAA===="),
        json!("data:application/octet-stream,plain"),
        json!(PNG_DATA_URI),
        json!(HUGE_PNG_DATA_URI),
        json!(5120),
        json!(5121),
        json!(5122),
        json!(5123),
        json!(5124),
        json!(5125),
        json!(5126),
        json!("SCALAR"),
        json!("VEC2"),
        json!("VEC3"),
        json!("VEC4"),
        json!("MAT2"),
        json!("MAT3"),
        json!("MAT4"),
        json!(34962),
        json!(34963),
        json!(5),
        json!(6),
        json!(7),
        json!("perspective"),
        json!("orthographic"),
        json!("point"),
        json!("spot"),
        json!("directional"),
        json!("KHR_lights_punctual"),
        json!("KHR_materials_ior"),
        json!("KHR_materials_transmission"),
        json!("KHR_draco_mesh_compression"),
        json!("image/png"),
        json!("image/jpeg"),
        json!("2.0"),
        json!("1.0"),
        json!("2.1"),
        json!("3.0"),
        json!(9728),
        json!(9729),
        json!(10497),
        json!(33071),
        json!(33648),
        json!("BLEND"),
        json!("MASK"),
        json!(true),
        json!(false),
        json!(null),
        json!({}),
        json!([]),
        json!([0]),
        json!([0, 0]),
        json!([0, 0, 0]),
        json!([1, 1, 1, 1]),
        json!([0, 0, 0, 0]),
        json!([1e39, 0, 0]),
        json!([0, 0, 0, 0, 0]),
        json!([0, 0]),
        json!([1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]),
        json!([0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]),
        json!([1e39, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]),
        json!({"POSITION": 0}),
        json!([{"POSITION": 0}]),
        json!({"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"}),
        json!({"buffer": 0, "byteLength": 36}),
        json!({"uri": "tri.bin", "byteLength": 44}),
        json!({"count": 1, "indices": {"bufferView": 1, "componentType": 5123},
               "values": {"bufferView": 0}}),
        json!({"mesh": 0}),
        json!({"camera": 0, "translation": [0, 0, 3]}),
        json!({"extensions": {"KHR_lights_punctual": {"light": 0}}}),
        json!({"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.01}}),
        json!({"type": "orthographic",
               "orthographic": {"xmag": 1, "ymag": 1, "znear": 0.01, "zfar": 100}}),
        json!({"type": "spot", "spot": {"innerConeAngle": 0.1, "outerConeAngle": 0.5}}),
        json!({"type": "point", "intensity": 10}),
        json!({"lights": [{"type": "directional"}]}),
        json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}),
        json!({"source": 0, "sampler": 0}),
        json!({"uri": PNG_DATA_URI}),
        json!({"bufferView": 0, "mimeType": "image/png"}),
        json!({"wrapS": 33071, "wrapT": 33648}),
    ]
}

/// A place in the document: one of [`PATHS`], and the indices its `*`s take in turn.
#[derive(Arbitrary)]
pub struct Place {
    path: u8,
    indices: [u8; 2],
}

impl Place {
    fn path(&self) -> &'static str {
        PATHS[self.path as usize % PATHS.len()]
    }

    fn segments(&self) -> Vec<&'static str> {
        self.path().split('/').collect()
    }
}

/// The path itself, for a reader of a replayed input.
impl std::fmt::Debug for Place {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} {:?}", self.path(), self.indices)
    }
}

/// What an edit writes.
#[derive(Arbitrary, Debug)]
pub enum Hostile {
    /// A value of [`dictionary`], modulo its length.
    Word(u8),
    Small(u8),
    Integer(i64),
    /// Not a number and the infinities become `null`, as serde_json writes them.
    Float(f64),
    Text(String),
    /// An array of `length % 20` copies of a dictionary value.
    Repeat {
        length: u8,
        word: u8,
    },
    /// What the document holds at another place (`null` where there is nothing).
    CopyOf(Place),
}

#[derive(Arbitrary, Debug)]
pub enum Edit {
    /// Writes the value at the place.
    Set(Place, Hostile),
    /// Appends the value to the array at the place (making it one).
    Push(Place, Hostile),
    /// Removes the field or the array element at the place.
    Remove(Place),
}

/// The document the edits start from.
#[derive(Arbitrary, Debug, Clone, Copy)]
pub enum Base {
    /// tests/it/hostile.rs's one triangle.
    Triangle,
    /// The triangle with a textured material, a camera and a spot light.
    LitTriangle,
    /// tests/data/Box.
    Box,
}

#[derive(Arbitrary, Debug)]
pub struct Input {
    base: Base,
    /// A `.glb` with buffer 0 in its binary chunk, or a `.gltf` beside its `.bin`.
    binary: bool,
    edits: Vec<Edit>,
}

impl Input {
    /// The input libFuzzer's bytes stand for, or `None` where they decode to none.
    pub fn decode(data: &[u8]) -> Option<Input> {
        Input::arbitrary_take_rest(Unstructured::new(data)).ok()
    }
}

/// The triangle of tests/it/hostile.rs: positions and indices in `tri.bin`.
fn triangle() -> Value {
    json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
             "min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 0.0]},
            {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}
        ],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 36},
            {"buffer": 0, "byteOffset": 36, "byteLength": 6}
        ],
        "buffers": [{"uri": "tri.bin", "byteLength": 44}]
    })
}

fn triangle_bin() -> Vec<u8> {
    let positions: [f32; 9] = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0];
    let indices: [u16; 4] = [0, 1, 2, 0];
    let mut bytes: Vec<u8> = positions.iter().flat_map(|p| p.to_le_bytes()).collect();
    bytes.extend(indices.iter().flat_map(|i| i.to_le_bytes()));
    bytes
}

fn lit_triangle() -> Value {
    let mut document = triangle();
    let extra = json!({
        "extensionsUsed": ["KHR_lights_punctual"],
        "nodes": [
            {"mesh": 0, "children": [1, 2]},
            {"camera": 0, "translation": [0.3, 0.3, 2.0]},
            {"extensions": {"KHR_lights_punctual": {"light": 0}},
             "translation": [0.0, 0.0, 1.0], "rotation": [0.0, 0.0, 0.0, 1.0]}
        ],
        "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.01}}],
        "extensions": {"KHR_lights_punctual": {"lights": [
            {"type": "spot", "color": [1.0, 0.9, 0.8], "intensity": 5.0, "range": 10.0,
             "spot": {"innerConeAngle": 0.2, "outerConeAngle": 0.6}}
        ]}},
        "materials": [{"pbrMetallicRoughness": {
            "baseColorFactor": [1.0, 0.5, 0.5, 1.0],
            "baseColorTexture": {"index": 0}
        }}],
        "textures": [{"source": 0, "sampler": 0}],
        "images": [{"uri": PNG_DATA_URI}],
        "samplers": [{"wrapS": 33071, "wrapT": 33648}]
    });
    let (Value::Object(document_fields), Value::Object(extra_fields)) = (&mut document, extra)
    else {
        unreachable!("both are JSON objects");
    };
    document_fields.extend(extra_fields);
    document["meshes"][0]["primitives"][0]["material"] = json!(0);
    document
}

impl Base {
    /// The document, the name of buffer 0's file, and its bytes.
    fn document(self) -> (Value, &'static str, Vec<u8>) {
        match self {
            Base::Triangle => (triangle(), "tri.bin", triangle_bin()),
            Base::LitTriangle => (lit_triangle(), "tri.bin", triangle_bin()),
            Base::Box => (
                serde_json::from_slice(include_bytes!("../../tests/data/Box/Box.gltf"))
                    .unwrap_or(Value::Null),
                "Box0.bin",
                include_bytes!("../../tests/data/Box/Box0.bin").to_vec(),
            ),
        }
    }
}

/// The value at `segments` (indices from `indices` in turn), created where missing.
fn slot<'a>(
    mut value: &'a mut Value,
    segments: &[&str],
    indices: &mut impl Iterator<Item = u8>,
) -> &'a mut Value {
    for &segment in segments {
        value = if segment == "*" {
            if !value.is_array() {
                *value = Value::Array(Vec::new());
            }
            let Value::Array(array) = value else {
                unreachable!("made an array above")
            };
            let i = usize::from(indices.next().unwrap_or(0)) % (array.len() + 1);
            if i == array.len() {
                array.push(Value::Null);
            }
            &mut array[i]
        } else {
            if !value.is_object() {
                *value = json!({});
            }
            let Value::Object(object) = value else {
                unreachable!("made an object above")
            };
            object.entry(segment).or_insert(Value::Null)
        };
    }
    value
}

/// The value at `place`, if the document has one there.
fn lookup<'a>(mut value: &'a Value, place: &Place) -> Option<&'a Value> {
    let mut indices = place.indices.iter().cycle();
    for segment in place.segments() {
        value = if segment == "*" {
            let array = value.as_array()?;
            array.get(usize::from(*indices.next()?) % array.len().max(1))?
        } else {
            value.get(segment)?
        };
    }
    Some(value)
}

impl Hostile {
    fn value(&self, document: &Value, words: &[Value]) -> Value {
        let word = |i: u8| words[i as usize % words.len()].clone();
        match self {
            Hostile::Word(i) => word(*i),
            Hostile::Small(n) => json!(n),
            Hostile::Integer(n) => json!(n),
            Hostile::Float(x) => json!(x),
            Hostile::Text(text) => json!(text),
            Hostile::Repeat { length, word: i } => {
                Value::Array(vec![word(*i); *length as usize % 20])
            }
            Hostile::CopyOf(place) => lookup(document, place).cloned().unwrap_or(Value::Null),
        }
    }
}

impl Edit {
    fn apply(&self, document: &mut Value, words: &[Value]) {
        match self {
            Edit::Set(place, hostile) => {
                let value = hostile.value(document, words);
                let mut indices = place.indices.into_iter().cycle();
                *slot(document, &place.segments(), &mut indices) = value;
            }
            Edit::Push(place, hostile) => {
                let value = hostile.value(document, words);
                let mut indices = place.indices.into_iter().cycle();
                let target = slot(document, &place.segments(), &mut indices);
                match target {
                    Value::Array(array) => array.push(value),
                    other => *other = Value::Array(vec![value]),
                }
            }
            Edit::Remove(place) => {
                let segments = place.segments();
                let Some((last, parent)) = segments.split_last() else {
                    return;
                };
                let mut indices = place.indices.into_iter().cycle();
                match slot(document, parent, &mut indices) {
                    Value::Array(array) if *last == "*" && !array.is_empty() => {
                        let i = usize::from(indices.next().unwrap_or(0)) % array.len();
                        array.remove(i);
                    }
                    Value::Object(object) => {
                        object.remove(*last);
                    }
                    _ => {}
                }
            }
        }
    }
}

/// A GLB file: the document as its JSON chunk, `bin` as its binary chunk.
fn glb(document: &[u8], bin: &[u8]) -> Vec<u8> {
    let padded = |bytes: &[u8], pad: u8| {
        let mut chunk = bytes.to_vec();
        chunk.resize(bytes.len().div_ceil(4) * 4, pad);
        chunk
    };
    let json_chunk = padded(document, b' ');
    let bin_chunk = padded(bin, 0);
    let length = 12 + 8 + json_chunk.len() + 8 + bin_chunk.len();
    let mut file = Vec::with_capacity(length);
    file.extend_from_slice(b"glTF");
    file.extend_from_slice(&2u32.to_le_bytes());
    file.extend_from_slice(&(length as u32).to_le_bytes());
    file.extend_from_slice(&(json_chunk.len() as u32).to_le_bytes());
    file.extend_from_slice(b"JSON");
    file.extend_from_slice(&json_chunk);
    file.extend_from_slice(&(bin_chunk.len() as u32).to_le_bytes());
    file.extend_from_slice(b"BIN\0");
    file.extend_from_slice(&bin_chunk);
    file
}

/// This process's folder for the target's files.
fn scratch_dir() -> PathBuf {
    std::env::temp_dir().join(format!(
        "specula-fuzz-gltf-structure-{}",
        std::process::id()
    ))
}

impl Input {
    /// The edited document, the name of buffer 0's file, and its bytes.
    pub fn edited(&self) -> (Value, &'static str, Vec<u8>) {
        let (mut document, bin_name, bin) = self.base.document();
        if self.binary
            && let Some(Value::Object(buffer)) = document.pointer_mut("/buffers/0")
        {
            buffer.remove("uri");
        }
        static WORDS: OnceLock<Vec<Value>> = OnceLock::new();
        let words = WORDS.get_or_init(dictionary);
        for edit in self.edits.iter().take(MAX_EDITS) {
            edit.apply(&mut document, words);
        }
        (document, bin_name, bin)
    }
}

/// Writes the edited document (and its buffer file) into `dir`: the scene's path.
fn write_scene(input: &Input, dir: &Path) -> Option<PathBuf> {
    let (document, bin_name, bin) = input.edited();
    let text = serde_json::to_vec(&document).ok()?;
    std::fs::write(dir.join(bin_name), &bin).ok()?;
    let path = if input.binary {
        let path = dir.join("scene.glb");
        std::fs::write(&path, glb(&text, &bin)).ok()?;
        path
    } else {
        let path = dir.join("scene.gltf");
        std::fs::write(&path, text).ok()?;
        path
    };
    Some(path)
}

/// What the target does with libFuzzer's bytes: `Ok` where the edited scene loaded,
/// prepared and rendered, the first error otherwise (the fuzzer only looks for panics;
/// the corpus replay checks that seeds still reach the renderer).
pub fn run(data: &[u8]) -> Result<(), String> {
    let input = Input::decode(data).ok_or("the bytes decode to no input")?;
    // Emptied first, so that what an input reads does not depend on the inputs before it.
    let dir = scratch_dir();
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
    let path = write_scene(&input, &dir).ok_or("the edited scene cannot be written")?;
    let scene = specula::Scene::load(&path).map_err(|e| e.to_string())?;
    let options = specula::RenderOptions {
        width: Some(4),
        height: Some(3),
        ..specula::RenderOptions::default()
    };
    let prepared = specula::prepare(&scene, &options).map_err(|e| e.to_string())?;
    specula::Engine::Cpu { fallback: None }
        .render(&prepared, &|_| {})
        .map_err(|e| e.to_string())?;
    Ok(())
}
