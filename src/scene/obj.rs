//! Wavefront OBJ, with its MTL material libraries, to [`Scene`].
//!
//! Geometry: one [`Mesh`] per object, group or change of material that tobj reads, its
//! polygons fanned into triangles; points and lines are not drawn. A vertex is a distinct
//! corner (position, texture coordinate, normal), as on a GPU. OBJ puts `v = 0` at an
//! image's bottom row and our textures (glTF's convention) at the top, so every texture
//! coordinate is read as `(u, 1 − v)`. Vertex colours (`v x y z r g b`) are taken as
//! linear RGB, with alpha 1.
//!
//! Materials map onto OpenGL's as [`material_from_mtl`] says; docs/obj-ply.md is the
//! same mapping for users. The OBJ, its libraries and its images are read only through
//! [`Resources`]: inside the scene's folder or those allowed.
//!
//! tobj reports a malformed file without a line number, and panics (or, in a release
//! build, indexes past the end) on a face index far out of range or a colour of fewer
//! than three numbers; [`check_obj`] and [`check_mtl`] read the text first, so that every
//! such file is refused with its line.

use std::borrow::Cow;
use std::cell::{Cell, RefCell};
use std::collections::{BTreeSet, HashMap, HashSet};
use std::io::Cursor;
use std::path::{Path, PathBuf};

use glam::{Vec2, Vec3, Vec4};

use super::resources::{
    BYTES_PER_TRIANGLE, LOADED_BYTES_PER_VERTEX, MAX_SCENE_FILE_BYTES, Resources,
};
use super::{LoadOptions, Material, Mesh, Sampler, Scene, TexelEncoding, Texture, TextureRef};
use crate::error::Error;

/// A material library as tobj reads it: the materials, and their indices by name.
type MaterialLibrary = (Vec<tobj::Material>, HashMap<String, usize>);

/// Largest MTL file read: far beyond any material library a tool writes.
const MAX_MTL_BYTES: u64 = 64 << 20;

/// Loads an OBJ file as a scene: its meshes and materials, framed by a camera from the
/// front and a little above and lit by a headlight (an OBJ has neither). Its material
/// libraries and images must lie in its folder or those `options` allows.
pub(crate) fn load(path: &Path, options: &LoadOptions) -> Result<Scene, Error> {
    super::mesh_file_scene(path, options, meshes)
}

/// Loads only the meshes of an OBJ file (for a TOML `[[mesh]] file = ...`), reading it
/// through `resources` and appending its materials to `scene.materials`, its textures to
/// `scene.textures` and its warnings to `scene.warnings`.
pub(crate) fn load_meshes_into(
    path: &Path,
    resources: &Resources,
    scene: &mut Scene,
) -> Result<Vec<Mesh>, Error> {
    let bytes = resources.read(path, path, MAX_SCENE_FILE_BYTES)?;
    meshes(path, &bytes, resources, scene)
}

/// The meshes of the OBJ file `path` whose bytes are `bytes`, with its materials and
/// textures appended to `scene`.
fn meshes(
    path: &Path,
    bytes: &[u8],
    resources: &Resources,
    scene: &mut Scene,
) -> Result<Vec<Mesh>, Error> {
    let fail = |message: String| Error::scene(path, message);
    let text = std::str::from_utf8(bytes)
        .map_err(|e| fail(format!("is not UTF-8 text (byte {})", e.valid_up_to())))?;
    let summary = check_obj(text).map_err(fail)?;
    resources
        .claim(
            summary.vertices * LOADED_BYTES_PER_VERTEX + summary.triangles * BYTES_PER_TRIANGLE,
            || format!("{} triangles", summary.triangles),
        )
        .map_err(fail)?;

    let libraries = Libraries {
        obj: path,
        folder: path.parent().unwrap_or(Path::new("")),
        resources,
        folders: RefCell::default(),
        warnings: RefCell::default(),
        error: RefCell::default(),
        missing: Cell::new(false),
    };
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ignore_points: true,
        ignore_lines: true,
    };
    // tobj fills a polyline (`l`) of three or more points as a polygon; lines are not
    // drawn, so they are blanked out first (keeping the other lines where they were).
    let text = if summary.polylines {
        let kept: Vec<&str> = text
            .lines()
            .map(|line| match line.split_whitespace().next() {
                Some("l") => "",
                _ => line,
            })
            .collect();
        Cow::Owned(kept.join("\n"))
    } else {
        Cow::Borrowed(text)
    };
    let loaded = tobj::load_obj_buf(&mut Cursor::new(text.as_bytes()), &options, |names| {
        libraries.load(names)
    });
    drop(text);
    if let Some(error) = libraries.error.take() {
        return Err(error);
    }
    let (models, materials) = loaded.map_err(|e| fail(format!("cannot read it: {e}")))?;
    // A library that could not be read failed the load above, and a missing one is a
    // warning: an error tobj still holds here says nothing more.
    let materials = materials.unwrap_or_default();
    scene.warnings.append(&mut libraries.warnings.take());
    let folders = libraries.folders.take();

    let first_material = scene.materials.len() as u32;
    let mut textures = HashMap::new();
    let mut unsupported = BTreeSet::new();
    for (i, m) in materials.iter().enumerate() {
        let name = &m.name;
        let mut material = material_from_mtl(m);
        if let Some(illum) = m.illumination_model
            && illum > 7
        {
            scene.warnings.push(format!(
                "{}: material \"{name}\": illum {illum} is not supported; shaded as illum 2",
                path.display()
            ));
        }
        note_unsupported(m, &mut unsupported);
        if let Some(map) = &m.diffuse_texture {
            // Options (`-s 2 2 1 wood.png`) come before the file name.
            let file = if map.starts_with('-') {
                scene.warnings.push(format!(
                    "{}: material \"{name}\": map_Kd options ignored (\"{map}\")",
                    path.display()
                ));
                map.split_whitespace().next_back().unwrap_or("")
            } else {
                map.as_str()
            };
            // A library's images are relative to its own folder.
            let folder = folders.get(i).map_or(libraries.folder, PathBuf::as_path);
            material.maps.base_color =
                colour_texture(path, &folder.join(file), resources, scene, &mut textures)?;
        }
        super::validate_material(&material)
            .map_err(|message| fail(format!("material \"{name}\": {message}")))?;
        scene.materials.push(material);
    }
    if !unsupported.is_empty() {
        scene.warnings.push(format!(
            "{}: MTL keys not supported, ignored: {}",
            path.display(),
            unsupported.into_iter().collect::<Vec<_>>().join(", ")
        ));
    }
    // Without a missing library to explain them, names that no library defines are
    // likely typos.
    if !libraries.missing.get() {
        let defined: HashSet<&str> = materials.iter().map(|m| m.name.as_str()).collect();
        let unknown: Vec<&str> = summary
            .materials_used
            .iter()
            .map(String::as_str)
            .filter(|name| !defined.contains(name))
            .collect();
        if !unknown.is_empty() {
            scene.warnings.push(format!(
                "{}: usemtl names material(s) no library defines ({}); using the default material",
                path.display(),
                unknown.join(", ")
            ));
        }
    }

    let mut meshes = Vec::with_capacity(models.len());
    for tobj::Model { mesh: m, name } in models {
        if m.indices.is_empty() {
            continue;
        }
        let vertex_count = m.positions.len() / 3;
        let vec3s = |values: &[f32]| -> Vec<Vec3> {
            values
                .chunks_exact(3)
                .map(|c| Vec3::new(c[0], c[1], c[2]))
                .collect()
        };
        // With a single index, tobj gives a vertex a normal or texture coordinate only
        // where its corner names one: given for some corners only, they are not one per
        // vertex, and are dropped.
        let normals = if m.normals.len() == 3 * vertex_count {
            vec3s(&m.normals)
        } else {
            if !m.normals.is_empty() {
                scene.warnings.push(format!(
                    "{}: object \"{name}\": normals given for some face corners only; computing smooth normals",
                    path.display()
                ));
            }
            Vec::new()
        };
        let uvs = if m.texcoords.len() == 2 * vertex_count {
            m.texcoords
                .chunks_exact(2)
                .map(|c| Vec2::new(c[0], 1.0 - c[1]))
                .collect()
        } else {
            if !m.texcoords.is_empty() {
                scene.warnings.push(format!(
                    "{}: object \"{name}\": texture coordinates given for some face corners only; ignored",
                    path.display()
                ));
            }
            Vec::new()
        };
        // check_obj made sure that every vertex has a colour or none has.
        let colors = if m.vertex_color.len() == 3 * vertex_count {
            m.vertex_color
                .chunks_exact(3)
                .map(|c| Vec4::new(c[0], c[1], c[2], 1.0))
                .collect()
        } else {
            Vec::new()
        };
        let mut mesh = Mesh {
            positions: vec3s(&m.positions),
            normals,
            uvs,
            colors,
            indices: m
                .indices
                .chunks_exact(3)
                .map(|t| [t[0], t[1], t[2]])
                .collect(),
            material: m
                .material_id
                .filter(|&i| i < materials.len())
                .map_or(0, |i| first_material + i as u32),
            name,
            ..Mesh::default()
        };
        super::finish_mesh(&mut mesh)
            .map_err(|message| fail(format!("object \"{}\": {message}", mesh.name)))?;
        meshes.push(mesh);
    }
    if meshes.is_empty() {
        scene
            .warnings
            .push(format!("{}: no faces: nothing to draw", path.display()));
    }
    Ok(meshes)
}

/// Maps an MTL material onto the OpenGL one; keys it lacks take OpenGL's defaults
/// ([`Material::default`]):
/// - `Ka` → ambient, `Kd` → diffuse, `Ks` → specular, `Ke` → emission;
/// - `Ns` → shininess, clamped to [0, 128], GL_SHININESS's range (MTL's goes to 1000);
/// - `d` (dissolve, 1 opaque) → transparency `1 − d` on every channel; without `d`,
///   `Tr` is taken as `1 − d`;
/// - `Ni` → ior, 1.5 when absent or not positive;
/// - `illum`: 0 constant colour (emission = `Kd`; ambient, diffuse and specular 0);
///   1 no highlight (specular 0); 2 as given; 3 mirror (reflectivity = `Ks`); 4 and 6
///   glass (reflectivity = `Ks`); 5 and 7 the same with Fresnel's split (`fresnel`).
///   Any other value is shaded as 2 (the loader warns).
///
/// `map_Kd` becomes the base-colour texture; the loader attaches it.
fn material_from_mtl(m: &tobj::Material) -> Material {
    let d = Material::default();
    let rgb = |c: Option<[f32; 3]>, default: Vec3| c.map_or(default, Vec3::from);
    let mut ambient = rgb(m.ambient, d.ambient);
    let mut diffuse = rgb(m.diffuse, d.diffuse);
    let mut specular = rgb(m.specular, d.specular);
    let mut emission = rgb(m.emissive, d.emission);
    // tobj keeps keys it does not know as text; check_mtl made sure Tr's is a number.
    let tr = m
        .unknown_param
        .get("Tr")
        .and_then(|value| value.split_whitespace().next()?.parse::<f32>().ok());
    let dissolve = m.dissolve.or(tr.map(|t| 1.0 - t)).unwrap_or(1.0);
    let mut reflectivity = d.reflectivity;
    let mut fresnel = d.fresnel;
    match m.illumination_model {
        Some(0) => {
            emission = diffuse;
            (ambient, diffuse, specular) = (Vec3::ZERO, Vec3::ZERO, Vec3::ZERO);
        }
        Some(1) => specular = Vec3::ZERO,
        Some(3 | 4 | 6) => reflectivity = specular,
        Some(5 | 7) => {
            reflectivity = specular;
            fresnel = true;
        }
        _ => {}
    }
    Material {
        name: m.name.clone(),
        ambient,
        diffuse,
        specular,
        // A NaN passes through clamp, and validation names it.
        shininess: m.shininess.map_or(d.shininess, |n| n.clamp(0.0, 128.0)),
        emission,
        reflectivity,
        transparency: Vec3::splat(1.0 - dissolve.clamp(0.0, 1.0)),
        ior: m
            .optical_density
            .filter(|n| n.is_finite() && *n > 0.0)
            .unwrap_or(d.ior),
        fresnel,
        ..Material::default()
    }
}

/// The colour texture a `map_Kd` names, loaded into `scene.textures` once per file
/// (`loaded` remembers which); `None`, with a warning, when the image file is missing.
/// The one place that knows how a texture is made and referred to.
fn colour_texture(
    obj: &Path,
    image: &Path,
    resources: &Resources,
    scene: &mut Scene,
    loaded: &mut HashMap<PathBuf, Option<u32>>,
) -> Result<Option<TextureRef>, Error> {
    if let Some(&index) = loaded.get(image) {
        return Ok(index.map(TextureRef::new));
    }
    let index = if is_missing(image) {
        scene.warnings.push(format!(
            "{}: texture image \"{}\" missing; using the material's colours",
            obj.display(),
            image.display()
        ));
        None
    } else {
        // map_Kd holds display colours, as glTF's base-colour texture does.
        let texture = Texture::load(
            obj,
            image,
            resources,
            Sampler::default(),
            TexelEncoding::Srgb8,
        )?;
        scene.textures.push(texture);
        Some(scene.textures.len() as u32 - 1)
    };
    loaded.insert(image.to_path_buf(), index);
    Ok(index.map(TextureRef::new))
}

/// Adds to `keys` the MTL keys of `m` that the mapping does not read.
fn note_unsupported(m: &tobj::Material, keys: &mut BTreeSet<String>) {
    let maps = [
        ("map_Ka", &m.ambient_texture),
        ("map_Ks", &m.specular_texture),
        ("map_Bump", &m.normal_texture),
        ("map_Ns", &m.shininess_texture),
        ("map_d", &m.dissolve_texture),
    ];
    keys.extend(
        maps.into_iter()
            .filter(|(_, map)| map.is_some())
            .map(|(key, _)| key.to_string()),
    );
    keys.extend(m.unknown_param.keys().filter(|k| *k != "Tr").cloned());
}

/// Whether nothing is at `path` (a broken link is something, and is refused as such when
/// read).
fn is_missing(path: &Path) -> bool {
    std::fs::symlink_metadata(path).is_err_and(|e| e.kind() == std::io::ErrorKind::NotFound)
}

/// The material libraries an OBJ file names, read for tobj's material loader. That loader
/// can answer only with a bare error code, so what went wrong is kept here.
struct Libraries<'a> {
    obj: &'a Path,
    /// The OBJ's folder, which `mtllib` names are relative to.
    folder: &'a Path,
    resources: &'a Resources,
    /// For each material, in tobj's order, the folder of its library.
    folders: RefCell<Vec<PathBuf>>,
    warnings: RefCell<Vec<String>>,
    /// The first library that could not be read: the load fails with it.
    error: RefCell<Option<Error>>,
    /// Whether a library named was missing.
    missing: Cell<bool>,
}

impl Libraries<'_> {
    /// tobj's material loader, for one `mtllib` line.
    fn load(&self, names: &Path) -> tobj::MTLLoadResult {
        self.read(names).map_err(|e| {
            let mut first = self.error.borrow_mut();
            if first.is_none() {
                *first = Some(e);
            }
            tobj::LoadError::OpenFileFailed
        })
    }

    /// The materials of one `mtllib` line. The format allows several file names on it,
    /// and tobj passes the whole line: one that names no file is split at its blanks.
    fn read(&self, names: &Path) -> Result<(Vec<tobj::Material>, HashMap<String, usize>), Error> {
        let line = names.to_string_lossy();
        let files: Vec<&str> =
            if line.contains(char::is_whitespace) && is_missing(&self.folder.join(names)) {
                line.split_whitespace().collect()
            } else {
                vec![line.trim()]
            };
        let mut materials = Vec::new();
        let mut index = HashMap::new();
        for file in files.into_iter().filter(|f| !f.is_empty()) {
            let Some((mut more, more_index)) = self.read_one(file)? else {
                continue;
            };
            let offset = materials.len();
            index.extend(more_index.into_iter().map(|(name, i)| (name, i + offset)));
            materials.append(&mut more);
        }
        Ok((materials, index))
    }

    /// The materials of the library `file`, or `None`, with a warning, when it is missing.
    fn read_one(&self, file: &str) -> Result<Option<MaterialLibrary>, Error> {
        let path = self.folder.join(file);
        if is_missing(&path) {
            self.missing.set(true);
            self.warnings.borrow_mut().push(format!(
                "{}: material library \"{file}\" missing; using the default material",
                self.obj.display()
            ));
            return Ok(None);
        }
        let fail = |message: String| {
            Error::scene(self.obj, format!("material library \"{file}\": {message}"))
        };
        let bytes = self.resources.read(self.obj, &path, MAX_MTL_BYTES)?;
        let text = std::str::from_utf8(&bytes)
            .map_err(|e| fail(format!("is not UTF-8 text (byte {})", e.valid_up_to())))?;
        let text = check_mtl(text).map_err(fail)?;
        let (materials, names) = tobj::load_mtl_buf(&mut Cursor::new(text.as_bytes()))
            .map_err(|e| fail(format!("cannot read it: {e}")))?;
        let folder = path.parent().unwrap_or(self.folder).to_path_buf();
        self.folders
            .borrow_mut()
            .extend(std::iter::repeat_n(folder, materials.len()));
        Ok(Some((materials, names)))
    }
}

/// What a first pass over an OBJ file finds.
struct ObjSummary {
    /// At most this many vertices come out (one per distinct corner).
    vertices: u64,
    /// Triangles after fanning the faces.
    triangles: u64,
    /// The names `usemtl` gives.
    materials_used: BTreeSet<String>,
    /// Whether there are lines (`l`).
    polylines: bool,
}

/// Checks, line by line, what tobj would refuse without saying where or would not survive:
/// numbers that are not numbers, vertices with colours beside vertices without, and face
/// indices out of range (tobj multiplies a texture coordinate's or a normal's index
/// unchecked). Indices count from 1; a negative one counts back from the last element
/// defined above it.
fn check_obj(text: &str) -> Result<ObjSummary, String> {
    const KINDS: [&str; 3] = ["vertex", "texture coordinate", "normal"];
    // Positive indices may name elements defined further down: count them all first.
    let mut total = [0i64; 3];
    for line in text.lines() {
        match line.split_whitespace().next() {
            Some("v") => total[0] += 1,
            Some("vt") => total[1] += 1,
            Some("vn") => total[2] += 1,
            _ => {}
        }
    }
    let mut defined = [0i64; 3];
    let mut corners = 0u64;
    let mut triangles = 0u64;
    let mut coloured = None;
    let mut materials_used = BTreeSet::new();
    let mut polylines = false;
    for (number, line) in text.lines().enumerate() {
        let at = |message: String| format!("line {}: {message}", number + 1);
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => {
                let mut values = [0f32; 7];
                let mut count = 0;
                for word in words {
                    let slot = values
                        .get_mut(count)
                        .ok_or_else(|| at("a vertex has more than x y z and r g b".to_string()))?;
                    *slot = word
                        .parse()
                        .map_err(|_| at(format!("\"{word}\" in a vertex is not a number")))?;
                    count += 1;
                }
                match count {
                    3 | 6 => {}
                    4 if values[3] != 0.0 => {}
                    4 => return Err(at("a vertex's w is 0".into())),
                    _ => {
                        return Err(at(format!(
                            "a vertex has {count} numbers: x y z, then w or r g b, were expected"
                        )));
                    }
                }
                let has_colour = count == 6;
                if *coloured.get_or_insert(has_colour) != has_colour {
                    return Err(at(
                        "some vertices have a colour (v x y z r g b) and others not".into(),
                    ));
                }
                defined[0] += 1;
            }
            Some("vt") => {
                if !leading_numbers(words, 2) {
                    return Err(at("a texture coordinate needs u and v".into()));
                }
                defined[1] += 1;
            }
            Some("vn") => {
                if !leading_numbers(words, 3) {
                    return Err(at("a normal needs x, y and z".into()));
                }
                defined[2] += 1;
            }
            Some(keyword @ ("f" | "l")) => {
                let mut count = 0u64;
                for corner in words {
                    count += 1;
                    for (kind, part) in corner.split('/').enumerate() {
                        if kind >= KINDS.len() {
                            return Err(at(format!(
                                "face corner \"{corner}\" has more than three indices"
                            )));
                        }
                        if part.is_empty() {
                            if kind == 0 {
                                return Err(at(format!(
                                    "face corner \"{corner}\" has no vertex index"
                                )));
                            }
                            continue;
                        }
                        let index: i64 = part.parse().map_err(|_| {
                            at(format!(
                                "face corner \"{corner}\": \"{part}\" is not a whole number"
                            ))
                        })?;
                        let (resolved, limit) = if index < 0 {
                            (defined[kind] + index, defined[kind])
                        } else {
                            (index - 1, total[kind])
                        };
                        if !(0..limit).contains(&resolved) {
                            return Err(at(if index < 0 {
                                format!(
                                    "face refers to {} {index}, but only {} precede it",
                                    KINDS[kind], defined[kind]
                                )
                            } else {
                                format!(
                                    "face refers to {} {index}, but the file has {} (from 1)",
                                    KINDS[kind], total[kind]
                                )
                            }));
                        }
                    }
                }
                polylines |= keyword == "l";
                if keyword == "f" {
                    if count == 0 {
                        return Err(at("a face without corners".into()));
                    }
                    if count >= 3 {
                        corners += count;
                        triangles += count - 2;
                    }
                }
            }
            Some("usemtl") => {
                // The name as tobj takes it: all after the first space.
                let name = line.split_once(' ').map_or("", |(_, rest)| rest).trim();
                if name.is_empty() {
                    return Err(at("usemtl needs a material name".into()));
                }
                if !materials_used.contains(name) {
                    materials_used.insert(name.to_string());
                }
            }
            _ => {}
        }
    }
    let at_least_one = |n: i64| n.max(1) as u64;
    let distinct = (total[0] as u64)
        .saturating_mul(at_least_one(total[1]))
        .saturating_mul(at_least_one(total[2]));
    Ok(ObjSummary {
        vertices: corners.min(distinct),
        triangles,
        materials_used,
        polylines,
    })
}

/// Whether the first `n` of `words` are there and are numbers: what tobj reads of them.
fn leading_numbers<'a>(mut words: impl Iterator<Item = &'a str>, n: usize) -> bool {
    (0..n).all(|_| words.next().is_some_and(|w| w.parse::<f32>().is_ok()))
}

/// Checks an MTL file, line by line, for what tobj would refuse without saying where or
/// would panic on (a colour of fewer than three numbers), and returns it as tobj is to
/// read it: a colour of one number is grey, as the MTL format has it, and is written out
/// as three.
fn check_mtl(text: &str) -> Result<String, String> {
    let is_number = |w: Option<&str>| w.is_some_and(|w| w.parse::<f32>().is_ok());
    let mut out = String::with_capacity(text.len() + 64);
    for (number, line) in text.lines().enumerate() {
        let at = |message: String| format!("line {}: {message}", number + 1);
        let mut words = line.split_whitespace();
        let key = words.next().unwrap_or("");
        let first = words.next();
        match key {
            "Ka" | "Kd" | "Ks" | "Ke" => {
                let (second, third) = (words.next(), words.next());
                match (first, second) {
                    (Some(grey), None) if is_number(first) => {
                        out.push_str(&format!("{key} {grey} {grey} {grey}\n"));
                        continue;
                    }
                    _ if is_number(first) && is_number(second) && is_number(third) => {}
                    (Some(kind @ ("spectral" | "xyz")), _) => {
                        return Err(at(format!("{key} {kind} is not supported; give r g b")));
                    }
                    _ => return Err(at(format!("{key} needs one or three numbers (r g b)"))),
                }
            }
            "Ns" | "Ni" | "d" | "Tr" if !is_number(first) => {
                return Err(at(format!("{key} needs a number")));
            }
            "illum" if first.is_none_or(|w| w.parse::<u8>().is_err()) => {
                return Err(at("illum needs a whole number from 0 to 10".into()));
            }
            "newmtl" if first.is_none() => return Err(at("newmtl needs a name".into())),
            _ if (key.starts_with("map_") || key == "bump") && first.is_none() => {
                return Err(at(format!("{key} needs a file name")));
            }
            _ => {}
        }
        out.push_str(line);
        out.push('\n');
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn face_indices_out_of_range_are_refused_with_their_line() {
        let cube = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\n";
        for (face, expected) in [
            (
                "f 1 2 4",
                "line 5: face refers to vertex 4, but the file has 3",
            ),
            (
                "f -1 -2 -4",
                "line 5: face refers to vertex -4, but only 3 precede it",
            ),
            ("f 0 1 2", "line 5: face refers to vertex 0"),
            ("f 1//2 2//1 3//1", "line 5: face refers to normal 2"),
            (
                "f 1/1 2/1 3/1",
                "line 5: face refers to texture coordinate 1",
            ),
            (
                "f 1//9223372036854775807 2 3",
                "line 5: face refers to normal",
            ),
            (
                "f 1//-9223372036854775808 2 3",
                "line 5: face refers to normal",
            ),
            ("f 1//1/1 2 3", "more than three indices"),
            ("f 1 x 3", "\"x\" is not a whole number"),
        ] {
            let error = check_obj(&format!("{cube}{face}\n"))
                .err()
                .unwrap_or_else(|| panic!("{face}: accepted"));
            assert!(
                error.starts_with("line 5: ") && error.contains(expected),
                "{face}: {error}"
            );
        }
        let summary = check_obj(&format!("{cube}f 1//1 2//1 3//1\nf -3 -2 -1\n")).unwrap();
        assert_eq!((summary.triangles, summary.vertices), (2, 3));
    }

    #[test]
    fn mtl_colours_are_checked_and_grey_is_written_out() {
        let checked = check_mtl("newmtl a\nKd 0.5\nKs 1 0.5 0.25\n").unwrap();
        assert_eq!(checked, "newmtl a\nKd 0.5 0.5 0.5\nKs 1 0.5 0.25\n");
        for (text, expected) in [
            (
                "newmtl a\nKd 0.5 0.5\n",
                "line 2: Kd needs one or three numbers",
            ),
            ("newmtl a\nKa\n", "line 2: Ka needs one or three numbers"),
            (
                "newmtl a\nKd spectral x.rfl\n",
                "line 2: Kd spectral is not supported",
            ),
            ("newmtl a\n\nNs high\n", "line 3: Ns needs a number"),
            (
                "newmtl a\nillum 300\n",
                "line 2: illum needs a whole number",
            ),
            ("newmtl\n", "line 1: newmtl needs a name"),
            ("newmtl a\nmap_Kd\n", "line 2: map_Kd needs a file name"),
        ] {
            let error = check_mtl(text).unwrap_err();
            assert!(error.starts_with(expected), "{text:?}: {error}");
        }
    }
}
