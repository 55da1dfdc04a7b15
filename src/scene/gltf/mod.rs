//! glTF 2.0 (`.gltf` and `.glb`) to [`Scene`].
//!
//! The node hierarchy is flattened into world-space meshes (one per primitive instance).
//! Materials map from metallic/roughness to the OpenGL model with the formula in
//! `material_from_gltf`; KHR_lights_punctual lights keep their own falloff.

mod validate;

use std::path::Path;

use glam::{Mat3, Mat4, Vec2, Vec3};
use gltf::khr_lights_punctual::Kind as GltfLightKind;
use gltf::mesh::Mode;

use super::resources::{
    BYTES_PER_TRIANGLE, Cap, LOADED_BYTES_PER_VERTEX, MAX_IMAGE_FILE_BYTES, MAX_SCENE_FILE_BYTES,
    Resources, read_regular_file,
};
use super::{
    Bounds, Camera, CameraChoice, Light, LightKind, LoadOptions, Material, Mesh, Projection, Scene,
    Texture, TextureError, Wrap,
};
use crate::error::Error;

/// Height of the image when a glTF camera gives only an aspect ratio.
const DEFAULT_HEIGHT: u32 = 600;

/// Loads a glTF scene viewed through camera `camera` (an index into the file's
/// `cameras`), or the first camera any node uses when `None` (or a framing one), with its
/// lights (or a headlight). Its buffers and images must lie in its folder or those
/// `options` allows.
pub(crate) fn load(path: &Path, options: &LoadOptions) -> Result<Scene, Error> {
    let camera = options.camera;
    let mut scene = Scene::default();
    scene.render.srgb = true;
    let resources = Resources::for_scene(path, options)?;
    let gltf = Document::open(path, &resources)?;
    let instances = gltf.instances();
    scene.meshes = gltf.meshes(&instances, &mut scene)?;

    let camera_count = gltf.document.cameras().count();
    if let Some(index) = camera.filter(|&i| i >= camera_count) {
        return Err(Error::scene(
            path,
            format!("--camera {index}: the file has {camera_count} camera(s)"),
        ));
    }
    let chosen = instances.iter().find_map(|(node, world)| {
        let c = node.camera()?;
        (camera.is_none() || camera == Some(c.index())).then_some((c, *world))
    });
    scene.cameras = gltf
        .document
        .cameras()
        .map(|c| CameraChoice {
            index: c.index(),
            name: c.name().map(str::to_string),
            camera: instances.iter().find_map(|(node, world)| {
                let used = node.camera()?.index() == c.index();
                used.then(|| camera_from_gltf(&c, world).0)
            }),
        })
        .collect();
    match chosen {
        Some((c, world)) => {
            let (camera, aspect) = camera_from_gltf(&c, &world);
            scene.camera = camera;
            scene.camera_index = Some(c.index());
            if let Some(aspect) = aspect.filter(|a| a.is_finite() && *a > 0.0) {
                scene.height = DEFAULT_HEIGHT;
                scene.width = ((DEFAULT_HEIGHT as f32 * aspect).round() as u32).max(1);
            }
        }
        None if camera.is_some() => {
            return Err(Error::scene(path, "the chosen camera is used by no node"));
        }
        None => scene.camera = framing_camera(&scene.bounds(), 45.0),
    }

    for (node, world) in &instances {
        if let Some(light) = node.light() {
            scene.lights.push(light_from_gltf(&light, world));
        }
    }
    if scene.lights.is_empty() {
        scene.lights.push(headlight(&scene.camera));
    }
    scene.validate(path)?;
    Ok(scene)
}

/// Loads only the meshes of a glTF file (for a TOML `[[mesh]] file = ...`), appending its
/// materials to `scene.materials` and its warnings to `scene.warnings`.
pub(crate) fn load_meshes_into(
    path: &Path,
    resources: &Resources,
    scene: &mut Scene,
) -> Result<Vec<Mesh>, Error> {
    let gltf = Document::open(path, resources)?;
    let instances = gltf.instances();
    gltf.meshes(&instances, scene)
}

/// A camera that frames `bounds` from the front and a little above, with the given
/// vertical field of view: what a glTF without a camera gets.
pub(crate) fn framing_camera(bounds: &Bounds, fov_y_deg: f32) -> Camera {
    // Non-finite bounds come from invalid geometry, which validation reports by name; a
    // camera computed from them would be reported first, as a camera error.
    if bounds.is_empty() || !(bounds.min.is_finite() && bounds.max.is_finite()) {
        return Camera::default();
    }
    let center = bounds.center();
    let radius = (0.5 * (bounds.max - bounds.min).length()).max(1e-3);
    let distance = radius / (0.5 * fov_y_deg.to_radians()).sin();
    Camera {
        eye: center + Vec3::new(0.0, 0.5, 1.0).normalize() * distance,
        target: center,
        up: Vec3::Y,
        projection: Projection::Perspective { fov_y_deg },
    }
}

/// The light a glTF without lights gets: a white directional light shining along the
/// view direction, as if mounted on the camera.
pub(crate) fn headlight(camera: &Camera) -> Light {
    Light {
        kind: LightKind::Directional {
            direction: (camera.eye - camera.target).normalize(),
        },
        ..Light::default()
    }
}

/// Maps a glTF metallic/roughness material to the OpenGL model:
/// - `ambient = base`;
/// - `diffuse = base · (1 − metallic · (1 − roughness))`: a smooth metal has no diffuse
///   lobe, and a rough one scatters its colour as broadly as a diffuse surface does;
/// - `specular = mix(0.04, base, metallic) · (1 − roughness)`: the Fresnel reflectance at
///   normal incidence, fading as the highlight spreads into the diffuse term;
/// - `shininess = clamp(2 / α² − 2, 0, 128)` with `α = roughness²`, the Phong exponent
///   whose lobe matches a Beckmann distribution of that roughness (Walter et al. 2007);
/// - `emission = emissive_factor`; the base-colour texture (from TEXCOORD_0) multiplies
///   ambient and diffuse;
/// - `reflectivity = base · metallic · (1 − roughness)`: smooth metals are mirrors tinted
///   by their colour, rough ones scatter rather than reflect;
/// - `transparency = base · transmission_factor` (KHR_materials_transmission), with
///   `ior` from KHR_materials_ior (1.5 without it) and Fresnel's split on whenever the
///   material transmits.
pub(crate) fn material_from_gltf(
    material: &gltf::Material,
    base_color_texture: Option<u32>,
) -> Material {
    let pbr = material.pbr_metallic_roughness();
    let [r, g, b, _] = pbr.base_color_factor();
    let base = Vec3::new(r, g, b);
    let metallic = pbr.metallic_factor().clamp(0.0, 1.0);
    let roughness = pbr.roughness_factor().clamp(0.0, 1.0);
    let transmission = material
        .transmission()
        .map_or(0.0, |t| t.transmission_factor().clamp(0.0, 1.0));
    let alpha = roughness * roughness;
    let shininess = if alpha > 0.0 {
        (2.0 / (alpha * alpha) - 2.0).clamp(0.0, 128.0)
    } else {
        128.0
    };
    Material {
        name: material.name().unwrap_or("").to_string(),
        ambient: base,
        diffuse: base * (1.0 - metallic * (1.0 - roughness)),
        specular: Vec3::splat(0.04).lerp(base, metallic) * (1.0 - roughness),
        shininess,
        emission: Vec3::from(material.emissive_factor()),
        reflectivity: base * metallic * (1.0 - roughness),
        transparency: base * transmission,
        ior: material
            .ior()
            .filter(|i| i.is_finite() && *i > 0.0)
            .unwrap_or(1.5),
        fresnel: transmission > 0.0,
        texture: base_color_texture,
    }
}

fn camera_from_gltf(camera: &gltf::Camera, world: &Mat4) -> (Camera, Option<f32>) {
    let eye = world.transform_point3(Vec3::ZERO);
    let forward = world.transform_vector3(-Vec3::Z).normalize_or_zero();
    let up = world.transform_vector3(Vec3::Y).normalize_or_zero();
    let (projection, aspect) = match camera.projection() {
        gltf::camera::Projection::Perspective(p) => (
            Projection::Perspective {
                fov_y_deg: p.yfov().to_degrees(),
            },
            p.aspect_ratio(),
        ),
        gltf::camera::Projection::Orthographic(o) => (
            Projection::Orthographic {
                half_height: o.ymag().abs(),
            },
            Some(o.xmag().abs() / o.ymag().abs()),
        ),
    };
    (
        Camera {
            eye,
            target: eye + forward,
            up,
            projection,
        },
        aspect,
    )
}

fn light_from_gltf(light: &gltf::khr_lights_punctual::Light, world: &Mat4) -> Light {
    let color = Vec3::from(light.color()) * light.intensity();
    let position = world.transform_point3(Vec3::ZERO);
    let direction = world.transform_vector3(-Vec3::Z).normalize_or_zero();
    let range = light.range();
    let kind = match light.kind() {
        GltfLightKind::Directional => LightKind::Directional {
            direction: -direction,
        },
        GltfLightKind::Point => LightKind::GltfPoint { position, range },
        GltfLightKind::Spot {
            inner_cone_angle,
            outer_cone_angle,
        } => LightKind::GltfSpot {
            position,
            direction,
            inner_cone_angle,
            outer_cone_angle,
            range,
        },
    };
    Light {
        kind,
        ambient: Vec3::ZERO,
        diffuse: color,
        specular: color,
    }
}

/// A parsed and checked glTF file with its buffers loaded (images are loaded when a
/// material uses them; missing image files must not stop a render).
struct Document<'p> {
    path: &'p Path,
    resources: &'p Resources,
    document: gltf::Document,
    buffers: Vec<Vec<u8>>,
}

impl<'p> Document<'p> {
    fn open(path: &'p Path, resources: &'p Resources) -> Result<Self, Error> {
        let fail = |message: String| Error::scene(path, message);
        let bytes = read_regular_file(path, MAX_SCENE_FILE_BYTES)?;
        if bytes.starts_with(b"glTF") {
            validate::check_glb(&bytes).map_err(|m| fail(format!("malformed glTF: {m}")))?;
        }
        let gltf = gltf::Gltf::from_slice_without_validation(&bytes)
            .map_err(|e| fail(format!("malformed glTF: {}", one_line(&e.to_string()))))?;
        drop(bytes);
        validate::check(gltf.document.as_json()).map_err(fail)?;
        let mut blob = gltf.blob;
        let mut buffers = Vec::new();
        for buffer in gltf.document.buffers() {
            let what = format!("buffer {}", buffer.index());
            let length = buffer.length();
            let data = match buffer.source() {
                gltf::buffer::Source::Bin => match (buffer.index(), blob.take()) {
                    (0, Some(blob)) => blob,
                    _ => {
                        return Err(fail(format!(
                            "{what} has no URI and is not the first buffer of a .glb with a BIN chunk"
                        )));
                    }
                },
                gltf::buffer::Source::Uri(uri) => {
                    load_uri(path, resources, uri, length as u64, Cap::Truncate).map_err(|e| {
                        match e {
                            UriError::Missing => fail(format!(
                                "{what}'s file \"{}\" does not exist",
                                validate::truncate(uri)
                            )),
                            UriError::Message(m) => fail(format!("{what}: {m}")),
                            UriError::Error(e) => e,
                        }
                    })?
                }
            };
            if data.len() < length {
                return Err(fail(format!(
                    "{what} holds {} bytes, fewer than its byteLength {length}",
                    data.len()
                )));
            }
            buffers.push(data);
        }
        validate::check_sparse_indices(gltf.document.as_json(), &buffers).map_err(fail)?;
        Ok(Document {
            path,
            resources,
            document: gltf.document,
            buffers,
        })
    }

    /// Every node of the default scene (or the first) with its world transform.
    fn instances(&self) -> Vec<(gltf::Node<'_>, Mat4)> {
        let mut out = Vec::new();
        let scene = self
            .document
            .default_scene()
            .or_else(|| self.document.scenes().next());
        let mut stack: Vec<(gltf::Node, Mat4)> = match scene {
            Some(s) => s.nodes().map(|n| (n, Mat4::IDENTITY)).collect(),
            None => Vec::new(),
        };
        // The stack pops from its end: push in reverse so that nodes come out in document
        // order (pre-order), and "the first camera" is the first one in the file.
        stack.reverse();
        // The glTF validator forbids cycles, but a malformed file may still have one: bound
        // the walk by the node count so that it cannot hang.
        let limit = self.document.nodes().count().max(1) * 64;
        while let Some((node, parent)) = stack.pop() {
            if out.len() >= limit {
                break;
            }
            let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
            let first_child = stack.len();
            for child in node.children() {
                stack.push((child, world));
            }
            stack[first_child..].reverse();
            out.push((node, world));
        }
        out
    }

    /// The world-space meshes of every instance, appending materials and warnings to `scene`.
    fn meshes(
        &self,
        instances: &[(gltf::Node<'_>, Mat4)],
        scene: &mut Scene,
    ) -> Result<Vec<Mesh>, Error> {
        let fail = |message: String| Error::scene(self.path, message);
        let textures = self.load_textures(scene)?;
        let first_material = scene.materials.len() as u32;
        scene.materials.extend(self.document.materials().map(|m| {
            let texture = m
                .pbr_metallic_roughness()
                .base_color_texture()
                .filter(|info| info.tex_coord() == 0)
                .and_then(|info| textures[info.texture().index()]);
            material_from_gltf(&m, texture)
        }));

        let mut meshes = Vec::new();
        for (node, world) in instances {
            let Some(mesh) = node.mesh() else { continue };
            let normal_matrix = Mat3::from_mat4(*world).inverse().transpose();
            for primitive in mesh.primitives() {
                let what = format!("mesh {} primitive {}", mesh.index(), primitive.index());
                // Every instance is a copy: claim its memory before making it, so that a
                // small file naming a large mesh many times is refused up front.
                let vertices = primitive
                    .get(&gltf::Semantic::Positions)
                    .map_or(0, |a| a.count() as u64);
                let corners = primitive.indices().map_or(vertices, |a| a.count() as u64);
                self.resources
                    .claim(
                        vertices * LOADED_BYTES_PER_VERTEX + corners / 3 * BYTES_PER_TRIANGLE,
                        || format!("{what} (node {}, {vertices} vertices)", node.index()),
                    )
                    .map_err(fail)?;
                let reader = primitive.reader(|b| self.buffers.get(b.index()).map(|d| &d[..]));
                let positions: Vec<Vec3> = reader
                    .read_positions()
                    .ok_or_else(|| fail(format!("{what} has no POSITION attribute")))?
                    .map(|p| world.transform_point3(Vec3::from(p)))
                    .collect();
                let normals: Vec<Vec3> = reader
                    .read_normals()
                    .map(|ns| ns.map(|n| normal_matrix * Vec3::from(n)).collect())
                    .unwrap_or_default();
                let uvs: Vec<Vec2> = reader
                    .read_tex_coords(0)
                    .map(|t| t.into_f32().map(Vec2::from).collect())
                    .unwrap_or_default();
                let vertex_indices: Vec<u32> = match reader.read_indices() {
                    Some(indices) => indices.into_u32().collect(),
                    None => (0..positions.len() as u32).collect(),
                };
                let indices = match triangles(primitive.mode(), &vertex_indices) {
                    Some(t) => t,
                    None => {
                        scene.warnings.push(format!(
                            "{}: {what} draws {:?}, not triangles: skipped",
                            self.path.display(),
                            primitive.mode()
                        ));
                        continue;
                    }
                };
                let uvs = if uvs.len() == positions.len() {
                    uvs
                } else {
                    Vec::new()
                };
                let mut out = Mesh {
                    name: mesh.name().unwrap_or("").to_string(),
                    positions,
                    normals,
                    uvs,
                    indices,
                    material: primitive
                        .material()
                        .index()
                        .map_or(0, |i| first_material + i as u32),
                    shading: None,
                };
                super::finish_mesh(&mut out).map_err(|m| fail(format!("{what}: {m}")))?;
                meshes.push(out);
            }
        }
        Ok(meshes)
    }

    /// Loads the image of every texture a material uses as its base colour into
    /// `scene.textures`; returns, per glTF texture, its index there. A missing or
    /// undecodable image gives a warning and no texture (the material factors alone are
    /// used); an image outside the folders the scene may read from is an error.
    fn load_textures(&self, scene: &mut Scene) -> Result<Vec<Option<u32>>, Error> {
        let used: std::collections::BTreeSet<usize> = self
            .document
            .materials()
            .filter_map(|m| m.pbr_metallic_roughness().base_color_texture())
            .filter(|info| info.tex_coord() == 0)
            .map(|info| info.texture().index())
            .collect();
        let mut missing = Vec::new();
        // Textures sharing an image and wrap modes share one decoded copy.
        let mut loaded_images: std::collections::HashMap<(usize, Wrap, Wrap), Option<u32>> =
            Default::default();
        let wrap = |mode: gltf::texture::WrappingMode| match mode {
            gltf::texture::WrappingMode::ClampToEdge => Wrap::ClampToEdge,
            gltf::texture::WrappingMode::MirroredRepeat => Wrap::MirroredRepeat,
            gltf::texture::WrappingMode::Repeat => Wrap::Repeat,
        };
        let mut result = vec![None; self.document.textures().len()];
        for texture in self
            .document
            .textures()
            .filter(|t| used.contains(&t.index()))
        {
            let image = texture.source();
            let sampler = texture.sampler();
            let (wrap_s, wrap_t) = (wrap(sampler.wrap_s()), wrap(sampler.wrap_t()));
            let key = (image.index(), wrap_s, wrap_t);
            if let Some(&index) = loaded_images.get(&key) {
                result[texture.index()] = index;
                continue;
            }
            let name = format!("image {}", image.index());
            let bytes = match image.source() {
                gltf::image::Source::Uri { uri, .. } => {
                    match load_uri(
                        self.path,
                        self.resources,
                        uri,
                        MAX_IMAGE_FILE_BYTES,
                        Cap::Refuse,
                    ) {
                        Ok(bytes) => Ok(bytes),
                        Err(UriError::Missing) => {
                            missing.push(validate::truncate(uri).to_string());
                            loaded_images.insert(key, None);
                            continue;
                        }
                        Err(UriError::Error(e @ Error::OutsideScene { .. })) => return Err(e),
                        Err(UriError::Error(e)) => Err(e.to_string()),
                        // Named once, below.
                        Err(UriError::Message(m)) => Err(m),
                    }
                }
                gltf::image::Source::View { view, .. } => {
                    // Views are checked against their buffers when the file is opened.
                    let buffer = &self.buffers[view.buffer().index()];
                    Ok(buffer[view.offset()..view.offset() + view.length()].to_vec())
                }
            };
            let decoded = match bytes {
                Ok(b) => Texture::decode_within(&b, &name, wrap_s, wrap_t, self.resources),
                Err(m) => Err(TextureError::Undecodable(m)),
            };
            let index = match decoded {
                Ok(t) => {
                    scene.textures.push(t);
                    Some(scene.textures.len() as u32 - 1)
                }
                Err(TextureError::TooLarge(message)) => {
                    return Err(Error::scene(self.path, format!("{name}: {message}")));
                }
                Err(TextureError::Undecodable(message)) => {
                    scene.warnings.push(format!(
                        "{}: {name}: {message}; using the material factors",
                        self.path.display()
                    ));
                    None
                }
            };
            loaded_images.insert(key, index);
            result[texture.index()] = index;
        }
        if !missing.is_empty() {
            missing.sort();
            missing.dedup();
            scene.warnings.push(format!(
                "{}: {} image file(s) missing ({}); using the material factors",
                self.path.display(),
                missing.len(),
                missing.join(", ")
            ));
        }
        Ok(result)
    }
}

/// Why a URI's bytes could not be had.
enum UriError {
    /// A relative file name that names no file.
    Missing,
    /// What is wrong with the URI itself.
    Message(String),
    /// The file could not be read.
    Error(Error),
}

/// The bytes a glTF URI (§3.6.1.1, §3.8.1) names: a base64 `data:` URI, or a relative
/// reference, percent-decoded and resolved against the file's folder within what
/// `resources` allows. At most `cap` bytes are read.
fn load_uri(
    source: &Path,
    resources: &Resources,
    uri: &str,
    cap: u64,
    mode: Cap,
) -> Result<Vec<u8>, UriError> {
    use base64::Engine as _;
    let shown = validate::truncate(uri);
    if let Some(rest) = uri.strip_prefix("data:") {
        let (_, data) = rest
            .split_once(";base64,")
            .ok_or_else(|| UriError::Message("a data URI that is not base64".into()))?;
        // Four characters give three bytes: the decoded size is known before decoding.
        if data.len() as u64 / 4 * 3 > cap.saturating_add(3) {
            return Err(UriError::Message(format!(
                "its data URI holds more than the {cap} bytes it may have"
            )));
        }
        return base64::engine::general_purpose::STANDARD
            .decode(data.trim_end())
            .map_err(|e| UriError::Message(format!("its data URI is not valid base64: {e}")));
    }
    // A scheme (RFC 3986 §3.1: letters, digits, +, -, . before a colon) makes the URI
    // absolute: file:, http: and their kind are not read.
    if let Some((scheme, _)) = uri.split_once(':')
        && !scheme.is_empty()
        && scheme
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '+' | '-' | '.'))
    {
        return Err(UriError::Message(format!(
            "URI \"{shown}\" is absolute ({scheme}:); only relative file names and data URIs are read"
        )));
    }
    let name = percent_decode(uri).ok_or_else(|| {
        UriError::Message(format!(
            "URI \"{shown}\" has a bad %-escape or is not UTF-8"
        ))
    })?;
    let base = source.parent().unwrap_or(Path::new("."));
    let path = base.join(name);
    if std::fs::symlink_metadata(&path).is_err_and(|e| e.kind() == std::io::ErrorKind::NotFound) {
        return Err(UriError::Missing);
    }
    match mode {
        Cap::Refuse => resources.read(source, &path, cap),
        Cap::Truncate => resources.read_prefix(source, &path, cap),
    }
    .map_err(UriError::Error)
}

/// The first line of a message from a library, without trailing blanks.
fn one_line(message: &str) -> &str {
    message.lines().next().unwrap_or("").trim_end()
}

/// Triangle index triples for a primitive mode, or `None` for points and lines.
fn triangles(mode: Mode, indices: &[u32]) -> Option<Vec<[u32; 3]>> {
    match mode {
        Mode::Triangles => Some(
            indices
                .chunks_exact(3)
                .map(|t| [t[0], t[1], t[2]])
                .collect(),
        ),
        Mode::TriangleStrip => Some(
            (2..indices.len())
                .map(|i| {
                    if i % 2 == 0 {
                        [indices[i - 2], indices[i - 1], indices[i]]
                    } else {
                        [indices[i - 1], indices[i - 2], indices[i]]
                    }
                })
                .collect(),
        ),
        Mode::TriangleFan => Some(
            (2..indices.len())
                .map(|i| [indices[0], indices[i - 1], indices[i]])
                .collect(),
        ),
        _ => None,
    }
}

/// Decodes the `%XX` escapes of a relative URI into a file name; `None` for an escape
/// that is not two hex digits or a result that is not UTF-8.
fn percent_decode(uri: &str) -> Option<String> {
    let bytes = uri.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = bytes.get(i + 1..i + 3)?;
            if !hex.iter().all(u8::is_ascii_hexdigit) {
                return None;
            }
            out.push(u8::from_str_radix(std::str::from_utf8(hex).ok()?, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}
