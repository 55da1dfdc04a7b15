//! Stanford PLY (ascii, binary little- and big-endian) to [`Scene`]: one mesh of the
//! `vertex` and `face` elements, with OpenGL's default material. Other elements are
//! read past.
//!
//! Vertices: `x y z` of any number type; where present, normals `nx ny nz`, texture
//! coordinates (`u v`, `s t`, `texture_u texture_v` or `texture_s texture_t`) and colours
//! `red green blue`, with `alpha`. PLY's `v`, like OBJ's, points up from the image's
//! bottom row while our textures put `v = 0` at the top, so coordinates are read as
//! `(u, 1 − v)`. Integer colours (`uchar`, `ushort`) are 8- or 16-bit display values, as
//! scanners and MeshLab write them: they are scaled to [0, 1] and decoded from sRGB to
//! linear. Float colours are taken as linear. Alpha is never decoded.
//!
//! Faces: the list `vertex_indices` (or `vertex_index`) of any integer type; a polygon
//! is fanned into triangles from its first corner. docs/obj-ply.md is the reference for
//! users.

use std::io::Cursor;
use std::path::Path;

use glam::{Vec2, Vec3, Vec4};
use ply_rs_bw::parser::{ParseError, Parser, Reader};
use ply_rs_bw::ply::{
    BeginList, ElementDef, Encoding, Header, Property, PropertyAccess, PropertyAccessResult,
    PropertyType, ScalarType,
};

use super::resources::{
    BYTES_PER_TRIANGLE, LOADED_BYTES_PER_VERTEX, MAX_SCENE_FILE_BYTES, Resources,
};
use super::{LoadOptions, Mesh, Scene, srgb_to_linear};
use crate::error::Error;

/// The names a face's corner list goes by.
const FACE_LISTS: [&str; 2] = ["vertex_indices", "vertex_index"];

/// Property pairs that hold texture coordinates, `(u, v)`.
const UV_PAIRS: [(&str, &str); 4] = [
    ("u", "v"),
    ("s", "t"),
    ("texture_u", "texture_v"),
    ("texture_s", "texture_t"),
];

/// Loads a PLY file as a scene: its mesh, framed by a camera from the front and a little
/// above and lit by a headlight (a PLY has neither).
pub(crate) fn load(path: &Path, options: &LoadOptions) -> Result<Scene, Error> {
    super::mesh_file_scene(path, options, meshes)
}

/// Loads only the mesh of a PLY file (for a TOML `[[mesh]] file = ...`), reading it
/// through `resources` and appending its warnings to `scene.warnings`. The mesh uses
/// material 0, OpenGL's default.
pub(crate) fn load_meshes_into(
    path: &Path,
    resources: &Resources,
    scene: &mut Scene,
) -> Result<Vec<Mesh>, Error> {
    let bytes = resources.read(path, path, MAX_SCENE_FILE_BYTES)?;
    meshes(path, &bytes, resources, scene)
}

/// The mesh of the PLY file `path` whose bytes are `bytes`: none, with a warning, for a
/// file without faces (a point cloud).
fn meshes(
    path: &Path,
    bytes: &[u8],
    resources: &Resources,
    scene: &mut Scene,
) -> Result<Vec<Mesh>, Error> {
    let fail = |message: String| Error::scene(path, message);
    // The magic number is checked here rather than by the parser, whose message would
    // quote the first line of whatever file this is.
    let magic = bytes.strip_prefix(b"ply").and_then(|rest| rest.first());
    if !matches!(magic, Some(b'\n' | b'\r' | b' ' | b'\t')) {
        return Err(fail(
            "is not a PLY file (it does not start with \"ply\")".into(),
        ));
    }
    let mut reader = Reader::new(Cursor::new(bytes));
    let header = Parser::<Skipped>::new()
        .read_header(&mut reader)
        .map_err(|e| fail(parse_message(&e, true)))?;
    let payload_bytes = (bytes.len() as u64).saturating_sub(reader.get_ref().position());
    let layout = Layout::of(&header, payload_bytes).map_err(fail)?;
    scene.warnings.extend(
        layout
            .warnings
            .iter()
            .map(|w| format!("{}: {w}", path.display())),
    );
    // A face is at least one triangle; polygons claim the rest once they are read.
    resources
        .claim(
            layout.vertices * LOADED_BYTES_PER_VERTEX + layout.faces * BYTES_PER_TRIANGLE,
            || format!("{} vertices and {} faces", layout.vertices, layout.faces),
        )
        .map_err(fail)?;

    // Line numbers mean something only in a text payload.
    let text = header.encoding == Encoding::Ascii;
    let payload_error = |e: ParseError| fail(parse_message(&e, text));
    let mut vertices = None;
    let mut faces = None;
    for (name, element) in &header.elements {
        match name.as_str() {
            "vertex" => {
                vertices = Some(
                    Parser::<PlyVertex>::new()
                        .read_payload_for_element(&mut reader, element, &header)
                        .map_err(payload_error)?,
                );
            }
            "face" => {
                faces = Some(
                    Parser::<PlyFace>::new()
                        .read_payload_for_element(&mut reader, element, &header)
                        .map_err(payload_error)?,
                );
            }
            _ => {
                Parser::<Skipped>::new()
                    .read_payload_for_element(&mut reader, element, &header)
                    .map_err(payload_error)?;
            }
        }
        // What follows the two elements read is not needed.
        if vertices.is_some() && (faces.is_some() || !layout.has_faces) {
            break;
        }
    }
    // Layout::of made sure there is a vertex element, so the loop read it.
    let vertices: Vec<PlyVertex> = vertices.unwrap_or_default();
    let Some(faces) = faces else {
        scene.warnings.push(format!(
            "{}: no faces (a point cloud?): nothing to draw",
            path.display()
        ));
        return Ok(Vec::new());
    };

    let vertex_count = vertices.len() as u32;
    let triangles: u64 = faces
        .iter()
        .map(|f| f.corners.len().saturating_sub(2) as u64)
        .sum();
    if let Some(more) = triangles.checked_sub(layout.faces).filter(|&n| n > 0) {
        resources
            .claim(more * BYTES_PER_TRIANGLE, || {
                format!("the {triangles} triangles of {} faces", layout.faces)
            })
            .map_err(fail)?;
    }
    let mut indices = Vec::with_capacity(triangles as usize);
    let mut skipped = 0usize;
    for (f, face) in faces.iter().enumerate() {
        if face.negative {
            return Err(fail(format!("face {f} has a negative vertex index")));
        }
        if let Some(&k) = face.corners.iter().find(|&&k| k >= vertex_count) {
            return Err(fail(format!(
                "face {f} has vertex index {k}, out of range for {vertex_count} vertices"
            )));
        }
        match face.corners.as_slice() {
            [first, rest @ ..] if rest.len() >= 2 => {
                indices.extend(rest.windows(2).map(|pair| [*first, pair[0], pair[1]]));
            }
            _ => skipped += 1,
        }
    }
    drop(faces);
    if skipped > 0 {
        scene.warnings.push(format!(
            "{}: {skipped} face(s) with fewer than three corners skipped",
            path.display()
        ));
    }

    let mut mesh = Mesh {
        name: path
            .file_stem()
            .map_or_else(String::new, |s| s.to_string_lossy().into_owned()),
        positions: vertices.iter().map(|v| v.position).collect(),
        normals: if layout.normals {
            vertices.iter().map(|v| v.normal).collect()
        } else {
            Vec::new()
        },
        uvs: if layout.uvs {
            vertices
                .iter()
                .map(|v| Vec2::new(v.uv.x, 1.0 - v.uv.y))
                .collect()
        } else {
            Vec::new()
        },
        colors: if layout.colors {
            vertices.iter().map(|v| v.color).collect()
        } else {
            Vec::new()
        },
        indices,
        material: 0,
        ..Mesh::default()
    };
    drop(vertices);
    super::finish_mesh(&mut mesh).map_err(fail)?;
    Ok(vec![mesh])
}

/// What the header says is to be read, checked before any of the payload is.
struct Layout {
    vertices: u64,
    /// 0 without a face element.
    faces: u64,
    has_faces: bool,
    normals: bool,
    uvs: bool,
    colors: bool,
    warnings: Vec<String>,
}

impl Layout {
    /// The layout of `header`, whose payload is `payload_bytes` long; refused when the
    /// vertex element or its positions are missing, when a colour or the corner list has
    /// a type that cannot be read as one, or when the payload is too short for the
    /// elements declared (a small file may declare billions, to take the memory).
    fn of(header: &Header, payload_bytes: u64) -> Result<Layout, String> {
        let vertex = header
            .elements
            .get("vertex")
            .ok_or_else(|| "has no vertex element".to_string())?;
        let scalar = |name: &str| {
            vertex
                .properties
                .get(name)
                .is_some_and(|p| matches!(p.data_type, PropertyType::Scalar(_)))
        };
        let missing: Vec<&str> = ["x", "y", "z"]
            .into_iter()
            .filter(|&c| !scalar(c))
            .collect();
        if !missing.is_empty() {
            return Err(format!(
                "the vertex element has no number {}",
                missing.join(", ")
            ));
        }
        if vertex.count > u32::MAX as usize {
            return Err(format!(
                "{} vertices are more than a mesh may have ({})",
                vertex.count,
                u32::MAX
            ));
        }
        let mut warnings = Vec::new();
        let normal = ["nx", "ny", "nz"];
        let normals = normal.iter().all(|&c| scalar(c));
        if !normals && normal.iter().any(|&c| scalar(c)) {
            warnings
                .push("vertex normals need nx, ny and nz; computing smooth normals instead".into());
        }
        let uvs = UV_PAIRS.iter().any(|&(u, v)| scalar(u) && scalar(v));
        let colors = ["red", "green", "blue"].iter().all(|&c| scalar(c));
        for channel in ["red", "green", "blue", "alpha"] {
            let Some(property) = vertex.properties.get(channel) else {
                continue;
            };
            if !matches!(
                property.data_type,
                PropertyType::Scalar(
                    ScalarType::UChar | ScalarType::UShort | ScalarType::Float | ScalarType::Double
                )
            ) {
                return Err(format!(
                    "vertex property {channel} is {}; a colour must be uchar, ushort, float or double",
                    type_name(&property.data_type)
                ));
            }
        }
        let face = header.elements.get("face");
        if let Some(face) = face {
            let Some(list) = FACE_LISTS.iter().find_map(|n| face.properties.get(*n)) else {
                return Err("the face element has no vertex_indices list".into());
            };
            if !matches!(&list.data_type, PropertyType::List(_, item) if is_integer(item)) {
                return Err(format!(
                    "face property {} is {}; it must be a list of integers",
                    list.name,
                    type_name(&list.data_type)
                ));
            }
        }
        let needed = header
            .elements
            .values()
            .map(|e| (e.count as u64).saturating_mul(least_bytes(e, header.encoding)))
            .fold(0u64, u64::saturating_add);
        // The last line of a text payload may lack its line break.
        let needed = match header.encoding {
            Encoding::Ascii => needed.saturating_sub(1),
            _ => needed,
        };
        if needed > payload_bytes {
            return Err(format!(
                "the header declares elements of at least {needed} bytes, but {payload_bytes} follow it (a truncated file?)"
            ));
        }
        Ok(Layout {
            vertices: vertex.count as u64,
            faces: face.map_or(0, |f| f.count as u64),
            has_faces: face.is_some(),
            normals,
            uvs,
            colors,
            warnings,
        })
    }
}

/// The fewest bytes one `element` takes in the payload: every scalar, and the count of
/// every list (which may be empty). In text, each value is a character and a blank.
fn least_bytes(element: &ElementDef, encoding: Encoding) -> u64 {
    element
        .properties
        .values()
        .map(|p| match (encoding, &p.data_type) {
            (Encoding::Ascii, _) => 2,
            (_, PropertyType::Scalar(t) | PropertyType::List(t, _)) => scalar_bytes(t),
        })
        .sum()
}

fn scalar_bytes(t: &ScalarType) -> u64 {
    match t {
        ScalarType::Char | ScalarType::UChar => 1,
        ScalarType::Short | ScalarType::UShort => 2,
        ScalarType::Int | ScalarType::UInt | ScalarType::Float => 4,
        ScalarType::Double => 8,
    }
}

fn is_integer(t: &ScalarType) -> bool {
    !matches!(t, ScalarType::Float | ScalarType::Double)
}

/// A property type as a PLY header writes it.
fn type_name(t: &PropertyType) -> String {
    let scalar = |t: &ScalarType| match t {
        ScalarType::Char => "char",
        ScalarType::UChar => "uchar",
        ScalarType::Short => "short",
        ScalarType::UShort => "ushort",
        ScalarType::Int => "int",
        ScalarType::UInt => "uint",
        ScalarType::Float => "float",
        ScalarType::Double => "double",
    };
    match t {
        PropertyType::Scalar(t) => scalar(t).to_string(),
        PropertyType::List(count, item) => format!("list {} {}", scalar(count), scalar(item)),
    }
}

/// A ply-rs error in one line: its first line, then the cause it quotes after `Error:`,
/// with the file's line number where the file is `text` there. The lines after the
/// first quote the file, which a message need not repeat.
fn parse_message(e: &ParseError, text: bool) -> String {
    let full = e.to_string();
    // Display puts "Line N: " before the message of an error with a line.
    let body = e
        .line()
        .and_then(|n| full.strip_prefix(&format!("Line {n}: ")))
        .unwrap_or(&full);
    let mut lines = body.lines();
    let mut message = lines.next().unwrap_or("").trim_end().to_string();
    if let Some(cause) = lines.find_map(|l| l.trim_start().strip_prefix("Error: ")) {
        message.push_str(": ");
        message.push_str(cause.trim_end().trim_end_matches(','));
    }
    // Our messages start in lower case, after the file's name ("Unexpected", not "PLY").
    if message
        .as_bytes()
        .get(1)
        .is_some_and(u8::is_ascii_lowercase)
    {
        message[..1].make_ascii_lowercase();
    }
    match e.line() {
        Some(n) if text => format!("line {n}: {message}"),
        _ => message,
    }
}

/// A vertex as the parser fills it, whatever number types the file uses; `Layout` says
/// which of its parts the file gives.
#[derive(Clone, Copy)]
struct PlyVertex {
    position: Vec3,
    normal: Vec3,
    /// As the file gives it, `v` up.
    uv: Vec2,
    /// Linear RGBA.
    color: Vec4,
}

impl PropertyAccess for PlyVertex {
    fn new() -> Self {
        PlyVertex {
            position: Vec3::ZERO,
            normal: Vec3::ZERO,
            uv: Vec2::ZERO,
            color: Vec4::ONE,
        }
    }

    fn set_property(&mut self, name: &str, property: Property) -> PropertyAccessResult {
        // A list on a vertex is nothing this loader reads.
        let Some(value) = property.to_f32_lossy() else {
            return PropertyAccessResult::Ignored;
        };
        match name {
            "x" => self.position.x = value,
            "y" => self.position.y = value,
            "z" => self.position.z = value,
            "nx" => self.normal.x = value,
            "ny" => self.normal.y = value,
            "nz" => self.normal.z = value,
            "u" | "s" | "texture_u" | "texture_s" => self.uv.x = value,
            "v" | "t" | "texture_v" | "texture_t" => self.uv.y = value,
            "red" => self.color.x = linear_colour(&property, value),
            "green" => self.color.y = linear_colour(&property, value),
            "blue" => self.color.z = linear_colour(&property, value),
            "alpha" => self.color.w = unit_alpha(&property, value),
            _ => return PropertyAccessResult::Ignored,
        }
        PropertyAccessResult::Set
    }
}

/// A colour channel in linear RGB: integers are display values (sRGB-encoded, scaled to
/// their type's range), floats are taken as linear already.
fn linear_colour(property: &Property, value: f32) -> f32 {
    match property {
        Property::UChar(c) => srgb_to_linear(f32::from(*c) / 255.0),
        Property::UShort(c) => srgb_to_linear(f32::from(*c) / 65535.0),
        _ => value,
    }
}

/// Alpha in [0, 1]: integers scaled to their type's range, floats as they are.
fn unit_alpha(property: &Property, value: f32) -> f32 {
    match property {
        Property::UChar(a) => f32::from(*a) / 255.0,
        Property::UShort(a) => f32::from(*a) / 65535.0,
        _ => value,
    }
}

/// A face as the parser fills it: its corners, or `negative` when the list held an index
/// below 0.
#[derive(Default)]
struct PlyFace {
    corners: Vec<u32>,
    negative: bool,
}

impl PropertyAccess for PlyFace {
    fn new() -> Self {
        PlyFace::default()
    }

    // The common `uint` list is read straight into the corners.
    fn begin_list_uint(&mut self, name: &str, _len: usize) -> BeginList<'_, u32> {
        if FACE_LISTS.contains(&name) {
            BeginList::Fill(&mut self.corners)
        } else {
            BeginList::UseSetter
        }
    }

    fn set_property(&mut self, name: &str, property: Property) -> PropertyAccessResult {
        if !FACE_LISTS.contains(&name) {
            return PropertyAccessResult::Ignored;
        }
        // Layout::of made sure the list holds integers: no list here means a negative.
        match property.to_u32_list() {
            Some(corners) => self.corners = corners,
            None => self.negative = true,
        }
        PropertyAccessResult::Set
    }
}

/// An element the loader reads past.
struct Skipped;

impl PropertyAccess for Skipped {
    fn new() -> Self {
        Skipped
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn layout(header: &str, payload_bytes: u64) -> Result<Layout, String> {
        let text = format!("ply\n{header}end_header\n");
        let header = Parser::<Skipped>::new()
            .read_header(&mut Reader::new(Cursor::new(text.as_bytes())))
            .unwrap();
        Layout::of(&header, payload_bytes)
    }

    #[test]
    fn a_header_is_checked_before_its_payload_is_read() {
        let positions = "property float x\nproperty float y\nproperty float z\n";
        let binary = "format binary_little_endian 1.0\n";
        let ok = layout(&format!("{binary}element vertex 2\n{positions}"), 24).unwrap();
        assert_eq!((ok.vertices, ok.faces, ok.has_faces), (2, 0, false));
        assert!(!(ok.normals || ok.uvs || ok.colors));
        for (header, expected) in [
            ("format ascii 1.0\n".to_string(), "has no vertex element"),
            (
                format!("{binary}element vertex 1\nproperty float x\nproperty float y\n"),
                "no number z",
            ),
            (
                format!("{binary}element vertex 4000000000\n{positions}"),
                "the header declares elements of at least 48000000000 bytes, but 24",
            ),
            (
                format!("{binary}element vertex 1\n{positions}property int red\n"),
                "vertex property red is int",
            ),
            (
                format!("{binary}element vertex 1\n{positions}element face 0\n"),
                "no vertex_indices list",
            ),
            (
                format!(
                    "{binary}element vertex 1\n{positions}element face 0\nproperty list uchar float vertex_indices\n"
                ),
                "face property vertex_indices is list uchar float",
            ),
        ] {
            let error = layout(&header, 24).err().unwrap();
            assert!(error.contains(expected), "{header:?}: {error}");
        }
    }
}
