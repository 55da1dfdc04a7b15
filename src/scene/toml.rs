//! Specula's own scene format: TOML whose names and defaults mirror `glLightfv` and
//! `glMaterialfv`. docs/scene-format.md is the reference.

use std::collections::HashMap;
use std::path::Path;

use glam::{Mat3, Vec3};
use serde::Deserialize;
use toml::Spanned;

use super::LoadOptions;
use super::resources::{BYTES_PER_TRIANGLE, LOADED_BYTES_PER_VERTEX, Resources, read_text_file};
use super::{
    AreaShape, Camera, Environment, Light, LightKind, Material, MaterialMaps, Mesh, Plane,
    Projection, RenderSettings, Sampler, Scene, ShadingMode, SpecularModel, Sphere, Spot,
    TexelEncoding, Texture, TextureRef,
};
use crate::error::Error;

/// Most vertices a `uv_sphere` may have (a 4096 × 4096 sphere): beyond, a typo in a
/// scene would take all the memory before anything could say so.
pub const MAX_UV_SPHERE_VERTICES: u64 = 1 << 24;

/// Largest TOML scene read: far beyond any scene written by hand or by a script.
const MAX_TOML_BYTES: u64 = 64 << 20;

/// Reads and parses a `.toml` scene; relative files resolve against its folder and must
/// lie inside it or in the folders `options` allows.
pub(crate) fn load(path: &Path, options: &LoadOptions) -> Result<Scene, Error> {
    let text = read_text_file(path, MAX_TOML_BYTES)?;
    let base = path.parent().unwrap_or(Path::new("."));
    let resources = Resources::for_scene(path, options)?;
    parse_with(&text, path, base, &resources)
}

/// Parses scene text. `source` names it in messages; `base` is the folder mesh files
/// are relative to, and the only one they may come from.
pub fn parse(text: &str, source: &Path, base: &Path) -> Result<Scene, Error> {
    parse_with(
        text,
        source,
        base,
        &Resources::for_folder(base, &LoadOptions::default())?,
    )
}

fn parse_with(
    text: &str,
    source: &Path,
    base: &Path,
    resources: &Resources,
) -> Result<Scene, Error> {
    let file: SceneFile = ::toml::from_str(text).map_err(|e| {
        let message = plain_words(&e.message().trim().replace('\n', " "));
        match e.span() {
            Some(span) => {
                let (line, column) = line_column(text, span.start);
                Error::scene(source, format!("line {line}, column {column}: {message}"))
            }
            None => Error::scene(source, message),
        }
    })?;
    let scene = file.into_scene(text, source, base, resources)?;
    scene.validate(source)?;
    Ok(scene)
}

/// serde's type names in a TOML error as a scene's author knows them.
fn plain_words(message: &str) -> String {
    let mut text = message
        .replace("expected u32", "expected a whole number, 0 or more")
        .replace("expected f32", "expected a number")
        .replace("expected a sequence", "expected an array")
        .replace(
            "data did not match any variant of untagged enum Scale",
            "expected a number or an array of three numbers",
        );
    // "expected struct CameraEntry": the loader's own type names mean "a table".
    while let Some(start) = text.find("struct ") {
        let name_end = text[start + 7..]
            .find(|c: char| !c.is_ascii_alphanumeric())
            .map_or(text.len(), |i| start + 7 + i);
        text.replace_range(start..name_end, "a table");
    }
    text
}

/// " (did you mean \"blue\"?)" for the nearest of `names` to a misspelt `name`, or the
/// names there are.
fn suggestion(name: &str, names: &[String]) -> String {
    let nearest = names
        .iter()
        .map(|n| (strsim::jaro_winkler(name, n), n))
        .max_by(|a, b| a.0.total_cmp(&b.0));
    match nearest {
        Some((score, n)) if score > 0.8 => format!(" (did you mean \"{n}\"?)"),
        _ if names.is_empty() => " (the scene defines no materials)".to_string(),
        _ => {
            let list: Vec<String> = names.iter().take(8).map(|n| format!("\"{n}\"")).collect();
            let more = if names.len() > 8 { ", ..." } else { "" };
            format!(" (the scene's materials: {}{more})", list.join(", "))
        }
    }
}

fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
    (line, column)
}

/// An RGB colour, written as `[r, g, b]` or `[r, g, b, a]` (alpha ignored).
#[derive(Clone, Copy, Debug)]
struct Rgb(Vec3);

impl<'de> Deserialize<'de> for Rgb {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = Vec::<f32>::deserialize(d)?;
        match v.as_slice() {
            [r, g, b] | [r, g, b, _] => Ok(Rgb(Vec3::new(*r, *g, *b))),
            _ => Err(serde::de::Error::custom(format!(
                "a colour has 3 or 4 components, not {}",
                v.len()
            ))),
        }
    }
}

/// `background = [r, g, b]`, a colour, or `background = "sky.hdr"`, an equirectangular
/// image around the scene.
#[derive(Clone, Debug)]
enum Background {
    Color(Rgb),
    Image(String),
}

impl<'de> Deserialize<'de> for Background {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = Background;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a colour [r, g, b] or the file name of an image")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Background, E> {
                Ok(Background::Image(v.to_string()))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                seq: A,
            ) -> Result<Background, A::Error> {
                let rgb = Rgb::deserialize(serde::de::value::SeqAccessDeserializer::new(seq))?;
                Ok(Background::Color(rgb))
            }
        }
        d.deserialize_any(Visitor)
    }
}

/// `scale = 2.0` or `scale = [sx, sy, sz]`.
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(untagged)]
enum Scale {
    Uniform(f32),
    PerAxis([f32; 3]),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneFile {
    camera: Option<CameraEntry>,
    #[serde(default)]
    render: RenderEntry,
    #[serde(default)]
    material: Vec<Spanned<MaterialEntry>>,
    #[serde(default)]
    light: Vec<Spanned<LightEntry>>,
    #[serde(default)]
    area_light: Vec<Spanned<AreaLightEntry>>,
    #[serde(default)]
    sphere: Vec<Spanned<SphereEntry>>,
    #[serde(default)]
    plane: Vec<Spanned<PlaneEntry>>,
    #[serde(default)]
    mesh: Vec<Spanned<MeshEntry>>,
    #[serde(default)]
    polygon: Vec<Spanned<PolygonEntry>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PolygonEntry {
    /// The corners in order, convex or not, in one plane.
    vertices: Vec<[f32; 3]>,
    material: Option<Spanned<String>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "lowercase")]
enum ProjectionName {
    Perspective,
    Orthographic,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CameraEntry {
    #[serde(default = "default_eye")]
    eye: [f32; 3],
    #[serde(default)]
    target: [f32; 3],
    #[serde(default = "default_up")]
    up: [f32; 3],
    #[serde(default = "default_fov")]
    fov_y_deg: f32,
    #[serde(default = "default_projection")]
    projection: ProjectionName,
    /// Half the image plane's height for an orthographic camera.
    #[serde(default = "default_half_height")]
    half_height: f32,
    /// Distance along the view axis where camera rays start.
    #[serde(default)]
    near: f32,
    /// Distance along the view axis where camera rays end; none for no end.
    far: Option<f32>,
    width: Option<u32>,
    height: Option<u32>,
}

fn default_eye() -> [f32; 3] {
    [0.0, 0.0, 5.0]
}
fn default_up() -> [f32; 3] {
    [0.0, 1.0, 0.0]
}
fn default_fov() -> f32 {
    45.0
}
fn default_projection() -> ProjectionName {
    ProjectionName::Perspective
}
fn default_half_height() -> f32 {
    1.0
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RenderEntry {
    shading: Option<ShadingMode>,
    specular_model: Option<SpecularModel>,
    global_ambient: Option<Rgb>,
    background: Option<Background>,
    /// Turns a background image about +Y, in degrees.
    background_rotation: Option<f32>,
    /// Multiplies a background image's values.
    background_intensity: Option<f32>,
    shadows: Option<bool>,
    srgb: Option<bool>,
    max_depth: Option<u32>,
    local_viewer: Option<bool>,
    two_side: Option<bool>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct MaterialEntry {
    name: String,
    /// GL_AMBIENT_AND_DIFFUSE: sets both (an explicit ambient or diffuse wins).
    ambient_and_diffuse: Option<Rgb>,
    ambient: Option<Rgb>,
    diffuse: Option<Rgb>,
    specular: Option<Rgb>,
    shininess: Option<f32>,
    emission: Option<Rgb>,
    reflectivity: Option<Rgb>,
    transparency: Option<Rgb>,
    ior: Option<f32>,
    fresnel: Option<bool>,
    /// A PNG or JPEG (sRGB) file, relative to the scene file, that multiplies ambient and
    /// diffuse at the hit's UV.
    texture: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct LightEntry {
    position: Option<[f32; 4]>,
    ambient: Option<Rgb>,
    diffuse: Option<Rgb>,
    specular: Option<Rgb>,
    spot_direction: Option<[f32; 3]>,
    spot_exponent: Option<f32>,
    spot_cutoff: Option<f32>,
    constant_attenuation: Option<f32>,
    linear_attenuation: Option<f32>,
    quadratic_attenuation: Option<f32>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "lowercase")]
enum AreaShapeName {
    Rect,
    Sphere,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct AreaLightEntry {
    shape: AreaShapeName,
    corner: Option<[f32; 3]>,
    edge_u: Option<[f32; 3]>,
    edge_v: Option<[f32; 3]>,
    center: Option<[f32; 3]>,
    radius: Option<f32>,
    #[serde(default = "default_samples")]
    samples: u32,
    ambient: Option<Rgb>,
    diffuse: Option<Rgb>,
    specular: Option<Rgb>,
    constant_attenuation: Option<f32>,
    linear_attenuation: Option<f32>,
    quadratic_attenuation: Option<f32>,
}

fn default_samples() -> u32 {
    16
}

impl AreaLightEntry {
    fn into_light(self) -> Result<Light, String> {
        let shape = match self.shape {
            AreaShapeName::Rect => {
                if self.center.is_some() || self.radius.is_some() {
                    return Err(
                        "a rect light has corner, edge_u and edge_v, not center or radius".into(),
                    );
                }
                match (self.corner, self.edge_u, self.edge_v) {
                    (Some(c), Some(u), Some(v)) => AreaShape::Rect {
                        corner: Vec3::from(c),
                        edge_u: Vec3::from(u),
                        edge_v: Vec3::from(v),
                    },
                    _ => return Err("a rect light needs corner, edge_u and edge_v".into()),
                }
            }
            AreaShapeName::Sphere => {
                if self.corner.is_some() || self.edge_u.is_some() || self.edge_v.is_some() {
                    return Err("a sphere light has center and radius, not corner or edges".into());
                }
                match (self.center, self.radius) {
                    (Some(c), Some(r)) => AreaShape::Sphere {
                        center: Vec3::from(c),
                        radius: r,
                    },
                    _ => return Err("a sphere light needs center and radius".into()),
                }
            }
        };
        let d = Light::default();
        Ok(Light {
            kind: LightKind::Area {
                shape,
                samples: self.samples,
                constant_attenuation: self.constant_attenuation.unwrap_or(1.0),
                linear_attenuation: self.linear_attenuation.unwrap_or(0.0),
                quadratic_attenuation: self.quadratic_attenuation.unwrap_or(0.0),
            },
            ambient: self.ambient.map_or(d.ambient, |c| c.0),
            diffuse: self.diffuse.map_or(d.diffuse, |c| c.0),
            specular: self.specular.map_or(d.specular, |c| c.0),
        })
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SphereEntry {
    center: [f32; 3],
    radius: f32,
    material: Option<Spanned<String>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PlaneEntry {
    normal: [f32; 3],
    #[serde(default)]
    d: f32,
    material: Option<Spanned<String>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct UvSphereEntry {
    #[serde(default)]
    center: [f32; 3],
    #[serde(default = "default_radius")]
    radius: f32,
    #[serde(default = "default_slices")]
    slices: u32,
    #[serde(default = "default_stacks")]
    stacks: u32,
}

fn default_radius() -> f32 {
    1.0
}
fn default_slices() -> u32 {
    32
}
fn default_stacks() -> u32 {
    16
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct MeshEntry {
    /// A glTF file, relative to the scene file.
    file: Option<String>,
    uv_sphere: Option<UvSphereEntry>,
    /// An inline mesh: positions, triangles as index triples, optional normals.
    positions: Option<Vec<[f32; 3]>>,
    indices: Option<Vec<[u32; 3]>>,
    normals: Option<Vec<[f32; 3]>>,
    /// Texture coordinates per position (v = 0 at the image's top row).
    uvs: Option<Vec<[f32; 2]>>,
    material: Option<Spanned<String>>,
    shading: Option<ShadingMode>,
    translate: Option<[f32; 3]>,
    scale: Option<Scale>,
    /// Rotation in degrees about x, then y, then z.
    rotate: Option<[f32; 3]>,
}

impl SceneFile {
    fn into_scene(
        self,
        text: &str,
        source: &Path,
        base: &Path,
        resources: &Resources,
    ) -> Result<Scene, Error> {
        let fail = |message: String| Error::scene(source, message);
        // Where an entry or value starts, for messages: "line 12".
        let line =
            |span: std::ops::Range<usize>| format!("line {}", line_column(text, span.start).0);
        let mut scene = Scene::default();

        let defaults = RenderSettings::default();
        let r = self.render;
        let (background, environment) = match &r.background {
            None => (defaults.background, None),
            Some(Background::Color(c)) => {
                if r.background_rotation.is_some() || r.background_intensity.is_some() {
                    return Err(fail(
                        "render: background_rotation and background_intensity belong to a background image"
                            .into(),
                    ));
                }
                (c.0, None)
            }
            Some(Background::Image(file)) => {
                let texture = Texture::load(
                    source,
                    &base.join(file),
                    resources,
                    Sampler::ENVIRONMENT,
                    TexelEncoding::Rgbe,
                )?;
                scene.textures.push(texture);
                let environment = Environment {
                    texture: scene.textures.len() as u32 - 1,
                    rotation_deg: r.background_rotation.unwrap_or(0.0),
                    intensity: r.background_intensity.unwrap_or(1.0),
                };
                (defaults.background, Some(environment))
            }
        };
        scene.render = RenderSettings {
            shading: r.shading.unwrap_or(defaults.shading),
            specular_model: r.specular_model.unwrap_or(defaults.specular_model),
            global_ambient: r.global_ambient.map_or(defaults.global_ambient, |c| c.0),
            background,
            shadows: r.shadows.unwrap_or(defaults.shadows),
            srgb: r.srgb.unwrap_or(defaults.srgb),
            max_depth: r.max_depth.unwrap_or(defaults.max_depth),
            local_viewer: r.local_viewer.unwrap_or(defaults.local_viewer),
            two_side: r.two_side.unwrap_or(defaults.two_side),
            environment,
        };

        let mut material_index = HashMap::new();
        for (i, m) in self.material.into_iter().enumerate() {
            let at = line(m.span());
            let m = m.into_inner();
            let d = Material::default();
            let index = scene.materials.len() as u32;
            if material_index.insert(m.name.clone(), index).is_some() {
                return Err(fail(format!(
                    "{at}: material {i}: name \"{}\" used twice",
                    m.name
                )));
            }
            let both = m.ambient_and_diffuse.map(|c| c.0);
            let texture = match &m.texture {
                Some(file) => {
                    let t = Texture::load(
                        source,
                        &base.join(file),
                        resources,
                        Sampler::default(),
                        TexelEncoding::Srgb8,
                    )?;
                    scene.textures.push(t);
                    Some(TextureRef::new(scene.textures.len() as u32 - 1))
                }
                None => None,
            };
            scene.materials.push(Material {
                name: m.name,
                ambient: m.ambient.map(|c| c.0).or(both).unwrap_or(d.ambient),
                diffuse: m.diffuse.map(|c| c.0).or(both).unwrap_or(d.diffuse),
                specular: m.specular.map_or(d.specular, |c| c.0),
                shininess: m.shininess.unwrap_or(d.shininess),
                emission: m.emission.map_or(d.emission, |c| c.0),
                reflectivity: m.reflectivity.map_or(d.reflectivity, |c| c.0),
                transparency: m.transparency.map_or(d.transparency, |c| c.0),
                ior: m.ior.unwrap_or(d.ior),
                fresnel: m.fresnel.unwrap_or(d.fresnel),
                maps: MaterialMaps {
                    base_color: texture,
                    ..MaterialMaps::NONE
                },
            });
            let material = scene.materials.last().expect("just pushed");
            super::validate_material(material).map_err(|message| {
                fail(format!(
                    "{at}: material {i} (\"{}\"): {message}",
                    material.name
                ))
            })?;
        }
        let names: Vec<String> = scene.materials[1..]
            .iter()
            .map(|m| m.name.clone())
            .collect();
        let lookup = |what: &str, name: &Option<Spanned<String>>| -> Result<u32, Error> {
            match name {
                None => Ok(0),
                Some(name) => material_index.get(name.get_ref()).copied().ok_or_else(|| {
                    let (line, column) = line_column(text, name.span().start);
                    fail(format!(
                        "line {line}, column {column}: {what}: unknown material \"{}\"{}",
                        name.get_ref(),
                        suggestion(name.get_ref(), &names)
                    ))
                }),
            }
        };

        // A light as its entry converts it, checked, or the error with its line and table.
        let checked = |table: &str, i: usize, at: String, light: Result<Light, String>| {
            light
                .and_then(|light| super::validate_light(&light).map(|()| light))
                .map_err(|message| fail(format!("{at}: {table} {i}: {message}")))
        };
        for (i, l) in self.light.into_iter().enumerate() {
            let at = line(l.span());
            scene
                .lights
                .push(checked("light", i, at, l.into_inner().into_light())?);
        }
        for (i, l) in self.area_light.into_iter().enumerate() {
            let at = line(l.span());
            scene
                .lights
                .push(checked("area_light", i, at, l.into_inner().into_light())?);
        }
        let material_count = scene.materials.len() as u32;
        for (i, s) in self.sphere.iter().enumerate() {
            let what = format!("sphere {i}");
            let sphere = Sphere {
                center: Vec3::from(s.get_ref().center),
                radius: s.get_ref().radius,
                material: lookup(&what, &s.get_ref().material)?,
            };
            super::validate_sphere(&sphere, material_count)
                .map_err(|message| fail(format!("{}: {what}: {message}", line(s.span()))))?;
            scene.spheres.push(sphere);
        }
        for (i, p) in self.plane.iter().enumerate() {
            let at = line(p.span());
            let p = p.get_ref();
            let normal = Vec3::from(p.normal);
            let length = normal.length();
            if !(length > 0.0 && length.is_finite()) {
                return Err(fail(format!(
                    "{at}: plane {i}: normal must be non-zero and finite"
                )));
            }
            let plane = Plane {
                normal: normal / length,
                d: p.d / length,
                material: lookup(&format!("plane {i}"), &p.material)?,
            };
            super::validate_plane(&plane, material_count)
                .map_err(|message| fail(format!("{at}: plane {i}: {message}")))?;
            scene.planes.push(plane);
        }
        for (i, p) in self.polygon.iter().enumerate() {
            let at = line(p.span());
            let p = p.get_ref();
            let vertices: Vec<Vec3> = p.vertices.iter().copied().map(Vec3::from).collect();
            let mut mesh = super::polygon::triangulate(&vertices)
                .map_err(|m| fail(format!("{at}: polygon {i}: {m}")))?;
            mesh.name = format!("polygon {i}");
            mesh.material = lookup(&format!("polygon {i}"), &p.material)?;
            scene.meshes.push(mesh);
        }
        for (i, m) in self.mesh.into_iter().enumerate() {
            let at = line(m.span());
            let m = m.into_inner();
            let what = format!("mesh {i}");
            let material = match &m.material {
                Some(_) => Some(lookup(&what, &m.material)?),
                None => None,
            };
            let meshes = m
                .build(&mut scene, source, base, resources, material)
                .map_err(|e| match e {
                    MeshError::Message(message) => fail(format!("{at}: {what}: {message}")),
                    MeshError::Scene(e) => e,
                })?;
            for mesh in &meshes {
                super::validate_mesh(mesh, scene.materials.len() as u32)
                    .map_err(|message| fail(format!("{at}: {what}: {message}")))?;
            }
            scene.meshes.extend(meshes);
        }

        match self.camera {
            Some(c) => {
                // Both lenses' values are checked, whichever is used.
                if !(c.fov_y_deg > 0.0 && c.fov_y_deg < 180.0) {
                    return Err(fail(format!(
                        "camera: fov_y_deg {} must be between 0 and 180 (exclusive)",
                        c.fov_y_deg
                    )));
                }
                if !(c.half_height > 0.0 && c.half_height.is_finite()) {
                    return Err(fail(format!(
                        "camera: half_height {} must be positive",
                        c.half_height
                    )));
                }
                scene.camera = Camera {
                    eye: Vec3::from(c.eye),
                    target: Vec3::from(c.target),
                    up: Vec3::from(c.up),
                    projection: match c.projection {
                        ProjectionName::Perspective => Projection::Perspective {
                            fov_y_deg: c.fov_y_deg,
                        },
                        ProjectionName::Orthographic => Projection::Orthographic {
                            half_height: c.half_height,
                        },
                    },
                    near: c.near,
                    far: c.far.unwrap_or(f32::INFINITY),
                };
                scene.width = c.width.unwrap_or(scene.width);
                scene.height = c.height.unwrap_or(scene.height);
            }
            None => scene.camera = super::gltf::framing_camera(&scene.bounds(), 45.0),
        }
        if scene.lights.is_empty() {
            scene.warnings.push(format!(
                "{}: no [[light]] or [[area_light]]: only emission and the global ambient light the scene",
                source.display()
            ));
        }
        Ok(scene)
    }
}

impl LightEntry {
    fn into_light(self) -> Result<Light, String> {
        let d = Light::default();
        let [x, y, z, w] = self.position.unwrap_or([0.0, 0.0, 1.0, 0.0]);
        if ![x, y, z, w].iter().all(|c| c.is_finite()) {
            return Err(format!("position [{x}, {y}, {z}, {w}] must be finite"));
        }
        let xyz = Vec3::new(x, y, z);
        // Every value written is checked, also those a directional light ignores: a bad
        // number is a mistake wherever it stands.
        let axis = self.spot_direction.unwrap_or([0.0, 0.0, -1.0]);
        if !axis.iter().all(|c| c.is_finite()) {
            return Err(format!("spot_direction {axis:?} must be finite"));
        }
        let spot = Spot {
            direction: Vec3::from(axis).try_normalize().unwrap_or(Vec3::ZERO),
            cutoff_deg: self.spot_cutoff.unwrap_or(180.0),
            exponent: self.spot_exponent.unwrap_or(0.0),
        };
        super::validate_spot(&spot)?;
        let attenuation = [
            self.constant_attenuation.unwrap_or(1.0),
            self.linear_attenuation.unwrap_or(0.0),
            self.quadratic_attenuation.unwrap_or(0.0),
        ];
        super::validate_attenuation(attenuation)?;
        let kind = if w == 0.0 {
            let length = xyz.length();
            if !(length > 0.0 && length.is_finite()) {
                return Err("directional light (w = 0) needs a non-zero direction".into());
            }
            LightKind::Directional {
                direction: xyz / length,
            }
        } else {
            let [
                constant_attenuation,
                linear_attenuation,
                quadratic_attenuation,
            ] = attenuation;
            LightKind::Positional {
                position: xyz / w,
                spot,
                constant_attenuation,
                linear_attenuation,
                quadratic_attenuation,
            }
        };
        Ok(Light {
            kind,
            ambient: self.ambient.map_or(d.ambient, |c| c.0),
            diffuse: self.diffuse.map_or(d.diffuse, |c| c.0),
            specular: self.specular.map_or(d.specular, |c| c.0),
        })
    }
}

enum MeshError {
    Message(String),
    Scene(Error),
}

impl From<String> for MeshError {
    fn from(message: String) -> Self {
        MeshError::Message(message)
    }
}

impl MeshEntry {
    /// The mesh's object-to-world transform for positions: translate · rotate · scale.
    fn transform(&self) -> Result<(Mat3, Vec3), String> {
        let scale = match self.scale {
            None => Vec3::ONE,
            Some(Scale::Uniform(s)) => Vec3::splat(s),
            Some(Scale::PerAxis(s)) => Vec3::from(s),
        };
        if !scale.is_finite() || scale.cmpeq(Vec3::ZERO).any() {
            return Err("scale must be finite and non-zero".into());
        }
        let [rx, ry, rz] = self.rotate.unwrap_or([0.0; 3]).map(f32::to_radians);
        let rotation =
            Mat3::from_rotation_z(rz) * Mat3::from_rotation_y(ry) * Mat3::from_rotation_x(rx);
        let linear = rotation * Mat3::from_diagonal(scale);
        let translate = Vec3::from(self.translate.unwrap_or([0.0; 3]));
        if !linear.is_finite() || !translate.is_finite() {
            return Err("transform has a non-finite number".into());
        }
        Ok((linear, translate))
    }

    fn build(
        self,
        scene: &mut Scene,
        source: &Path,
        base: &Path,
        resources: &Resources,
        material: Option<u32>,
    ) -> Result<Vec<Mesh>, MeshError> {
        let (linear, translate) = self.transform()?;
        let sources = [
            self.file.is_some(),
            self.uv_sphere.is_some(),
            self.positions.is_some(),
        ];
        if sources.iter().filter(|&&s| s).count() != 1 {
            return Err("give exactly one of file, uv_sphere or positions"
                .to_string()
                .into());
        }
        if self.positions.is_none()
            && (self.indices.is_some() || self.normals.is_some() || self.uvs.is_some())
        {
            return Err(
                "indices, normals and uvs belong to an inline mesh (positions)"
                    .to_string()
                    .into(),
            );
        }
        let mut meshes = if let Some(file) = &self.file {
            let path = resources
                .resolve(source, &base.join(file))
                .map_err(MeshError::Scene)?;
            match super::extension(&path).as_deref() {
                Some("obj") => super::obj::load_meshes_into(&path, resources, scene),
                Some("ply") => super::ply::load_meshes_into(&path, resources, scene),
                _ => super::gltf::load_meshes_into(&path, resources, scene),
            }
            .map_err(MeshError::Scene)?
        } else if let Some(s) = &self.uv_sphere {
            if s.slices < 3 || s.stacks < 2 {
                return Err("uv_sphere needs at least 3 slices and 2 stacks"
                    .to_string()
                    .into());
            }
            if !(s.radius > 0.0 && s.radius.is_finite()) {
                return Err("uv_sphere radius must be positive".to_string().into());
            }
            let vertices = (s.slices as u64 + 1) * (s.stacks as u64 + 1);
            if vertices > MAX_UV_SPHERE_VERTICES {
                return Err(format!(
                    "uv_sphere with {} slices and {} stacks has {vertices} vertices, more than {MAX_UV_SPHERE_VERTICES}",
                    s.slices, s.stacks
                )
                .into());
            }
            let triangles = 2 * s.slices as u64 * s.stacks as u64;
            resources.claim(
                vertices * LOADED_BYTES_PER_VERTEX + triangles * BYTES_PER_TRIANGLE,
                || format!("uv_sphere with {} slices and {} stacks", s.slices, s.stacks),
            )?;
            vec![super::uv_sphere(
                Vec3::from(s.center),
                s.radius,
                s.slices,
                s.stacks,
            )]
        } else {
            let positions: Vec<Vec3> = self
                .positions
                .unwrap_or_default()
                .into_iter()
                .map(Vec3::from)
                .collect();
            let indices = match self.indices {
                Some(indices) => indices,
                None => {
                    if !positions.len().is_multiple_of(3) {
                        return Err(format!(
                            "{} positions without indices is not a whole number of triangles",
                            positions.len()
                        )
                        .into());
                    }
                    (0..positions.len() as u32 / 3)
                        .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
                        .collect()
                }
            };
            let normals = self
                .normals
                .unwrap_or_default()
                .into_iter()
                .map(Vec3::from)
                .collect();
            let uvs: Vec<glam::Vec2> = self
                .uvs
                .unwrap_or_default()
                .into_iter()
                .map(glam::Vec2::from)
                .collect();
            if !uvs.is_empty() && uvs.len() != positions.len() {
                return Err(format!("{} uvs for {} positions", uvs.len(), positions.len()).into());
            }
            let mut mesh = Mesh {
                positions,
                normals,
                uvs,
                indices,
                ..Mesh::default()
            };
            super::finish_mesh(&mut mesh)?;
            vec![mesh]
        };
        let normal_matrix = linear.inverse().transpose();
        for mesh in &mut meshes {
            for p in &mut mesh.positions {
                *p = linear * *p + translate;
            }
            for n in &mut mesh.normals {
                *n = (normal_matrix * *n).try_normalize().unwrap_or(Vec3::Z);
            }
            if let Some(material) = material {
                mesh.material = material;
            }
            if self.shading.is_some() {
                mesh.shading = self.shading;
            }
            super::drop_degenerate_triangles(mesh);
        }
        Ok(meshes)
    }
}
