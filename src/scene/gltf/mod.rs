//! glTF 2.0 (`.gltf` and `.glb`) to [`Scene`].
//!
//! The node hierarchy is flattened into world-space meshes (one per primitive instance).
//! Materials map from metallic/roughness to the OpenGL model with the formula in
//! `material_from_gltf`; KHR_lights_punctual lights keep their own falloff.

mod validate;

use std::path::Path;

use glam::{Mat3, Mat4, Vec2, Vec3, Vec4};
use gltf::khr_lights_punctual::Kind as GltfLightKind;
use gltf::mesh::Mode;

use super::resources::{
    BYTES_PER_TRIANGLE, Cap, LOADED_BYTES_PER_VERTEX, MAX_IMAGE_FILE_BYTES, MAX_SCENE_FILE_BYTES,
    Resources, read_regular_file,
};
use super::{
    AlphaMode, Bounds, Camera, CameraChoice, Filter, Light, LightKind, LoadOptions, Material,
    MaterialMaps, Mesh, Pbr, Projection, Sampler, Scene, TexelEncoding, Texture, TextureError,
    TextureRef, TextureTransform, Wrap,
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
        ..Camera::default()
    }
}

/// The light a scene without lights gets: a white point light at the eye, as if mounted
/// on the camera, unattenuated. Every surface the camera sees also sees the light, so it
/// lights a model inside enclosing geometry (a sky box, a room) too, and its shadows fall
/// where the eye cannot see them.
pub(crate) fn headlight(camera: &Camera) -> Light {
    Light {
        kind: LightKind::Positional {
            position: camera.eye,
            spot: super::Spot {
                direction: (camera.target - camera.eye).normalize_or_zero(),
                cutoff_deg: 180.0,
                exponent: 0.0,
            },
            constant_attenuation: 1.0,
            linear_attenuation: 0.0,
            quadratic_attenuation: 0.0,
        },
        ..Light::default()
    }
}

/// glTF's metallic-roughness factors of `material` (metalness, roughness and
/// transmission clamped to [0, 1]).
fn pbr_factors(material: &gltf::Material) -> Pbr {
    let pbr = material.pbr_metallic_roughness();
    let [r, g, b, _] = pbr.base_color_factor();
    Pbr {
        base_color: Vec3::new(r, g, b),
        metallic: pbr.metallic_factor().clamp(0.0, 1.0),
        roughness: pbr.roughness_factor().clamp(0.0, 1.0),
        transmission: material
            .transmission()
            .map_or(0.0, |t| t.transmission_factor().clamp(0.0, 1.0)),
    }
}

/// Maps a glTF metallic/roughness material to the OpenGL model: its factors' terms by
/// [`Pbr::terms`] (which says why each is what it is), with
/// - `emission = emissive_factor · emissive_strength` (KHR_materials_emissive_strength),
///   times the emissive texture;
/// - `ior` from KHR_materials_ior (1.5 without it) and Fresnel's split on whenever the
///   material transmits.
///
/// The base colour is the factor times the base-colour texture and the vertex colour,
/// metalness and roughness the factors times the metallic-roughness texture's B and G:
/// with textures the terms are derived per texel by the same mapping
/// (`cpu::shading::pbr_terms` and its GLSL twin), from `maps.pbr`.
pub(crate) fn material_from_gltf(material: &gltf::Material, maps: MaterialMaps) -> Material {
    let factors = pbr_factors(material);
    let terms = factors.terms();
    let strength = material
        .emissive_strength()
        .filter(|s| s.is_finite() && *s >= 0.0)
        .unwrap_or(1.0);
    Material {
        name: material.name().unwrap_or("").to_string(),
        ambient: terms.ambient,
        diffuse: terms.diffuse,
        specular: terms.specular,
        shininess: terms.shininess,
        emission: Vec3::from(material.emissive_factor()) * strength,
        reflectivity: terms.reflectivity,
        transparency: terms.transparency,
        ior: material
            .ior()
            .filter(|i| i.is_finite() && *i > 0.0)
            .unwrap_or(1.5),
        fresnel: factors.transmission > 0.0,
        maps,
    }
}

/// The default material of a primitive without one (glTF 2.0 §3.9.6: white, fully
/// metallic and rough, single-sided), in the OpenGL mapping.
fn default_gltf_material() -> Material {
    let base = Vec3::ONE;
    Material {
        name: "glTF default".into(),
        ambient: base,
        diffuse: base,
        specular: Vec3::ZERO,
        shininess: 0.0,
        maps: MaterialMaps {
            double_sided: false,
            ..MaterialMaps::NONE
        },
        ..Material::default()
    }
}

/// KHR_texture_transform as a textureInfo's extension object gives it (normal and
/// occlusion textures have no accessor for it in the gltf crate).
fn transform_from_json(value: Option<&serde_json::Value>) -> (TextureTransform, Option<u32>) {
    let Some(value) = value else {
        return (TextureTransform::IDENTITY, None);
    };
    let pair = |key: &str, default: Vec2| {
        value
            .get(key)
            .and_then(|v| v.as_array())
            .filter(|a| a.len() == 2)
            .and_then(|a| Some(Vec2::new(a[0].as_f64()? as f32, a[1].as_f64()? as f32)))
            .unwrap_or(default)
    };
    let transform = TextureTransform {
        offset: pair("offset", Vec2::ZERO),
        rotation: value
            .get("rotation")
            .and_then(|r| r.as_f64())
            .unwrap_or(0.0) as f32,
        scale: pair("scale", Vec2::ONE),
    };
    let tex_coord = value
        .get("texCoord")
        .and_then(|t| t.as_u64())
        .map(|t| t.min(u32::MAX as u64) as u32);
    (transform, tex_coord)
}

fn camera_from_gltf(camera: &gltf::Camera, world: &Mat4) -> (Camera, Option<f32>) {
    let eye = world.transform_point3(Vec3::ZERO);
    let forward = world.transform_vector3(-Vec3::Z).normalize_or_zero();
    let up = world.transform_vector3(Vec3::Y).normalize_or_zero();
    let (projection, aspect, near, far) = match camera.projection() {
        gltf::camera::Projection::Perspective(p) => (
            Projection::Perspective {
                fov_y_deg: p.yfov().to_degrees(),
            },
            p.aspect_ratio(),
            p.znear(),
            p.zfar(),
        ),
        gltf::camera::Projection::Orthographic(o) => (
            Projection::Orthographic {
                half_height: o.ymag().abs(),
            },
            Some(o.xmag().abs() / o.ymag().abs()),
            o.znear(),
            Some(o.zfar()),
        ),
    };
    (
        Camera {
            eye,
            target: eye + forward,
            up,
            projection,
            near,
            far: far.unwrap_or(f32::INFINITY),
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
        // Only what an instanced primitive uses is decoded.
        let mut used_materials = std::collections::BTreeSet::new();
        let mut uses_default_material = false;
        for (node, _) in instances {
            for primitive in node.mesh().iter().flat_map(|m| m.primitives()) {
                match primitive.material().index() {
                    Some(i) => {
                        used_materials.insert(i);
                    }
                    None => uses_default_material = true,
                }
            }
        }
        let textures = self.load_textures(scene, &used_materials)?;
        let first_material = scene.materials.len() as u32;
        let materials: Vec<Material> = self
            .document
            .materials()
            .map(|m| {
                let maps = if used_materials.contains(&m.index().unwrap_or(usize::MAX)) {
                    self.material_maps(&m, &textures, &mut scene.warnings)
                } else {
                    MaterialMaps::NONE
                };
                material_from_gltf(&m, maps)
            })
            .collect();
        scene.materials.extend(materials);
        let default_material = if uses_default_material {
            scene.materials.push(default_gltf_material());
            scene.materials.len() as u32 - 1
        } else {
            0
        };

        let mut meshes = Vec::new();
        for (node, world) in instances {
            let Some(mesh) = node.mesh() else { continue };
            let normal_matrix = Mat3::from_mat4(*world).inverse().transpose();
            let linear = Mat3::from_mat4(*world);
            // A mirroring transform turns the handedness of the tangent frame.
            let mirrored = linear.determinant() < 0.0;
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
                let n = positions.len();
                let normals: Vec<Vec3> = reader
                    .read_normals()
                    .map(|ns| ns.map(|n| normal_matrix * Vec3::from(n)).collect())
                    .unwrap_or_default();
                let tex_coords = |set: u32| -> Vec<Vec2> {
                    let uvs: Vec<Vec2> = reader
                        .read_tex_coords(set)
                        .map(|t| t.into_f32().map(Vec2::from).collect())
                        .unwrap_or_default();
                    if uvs.len() == n { uvs } else { Vec::new() }
                };
                let (uvs, uvs1) = (tex_coords(0), tex_coords(1));
                let colors: Vec<Vec4> = reader
                    .read_colors(0)
                    .map(|c| c.into_rgba_f32().map(Vec4::from).collect())
                    .filter(|c: &Vec<Vec4>| c.len() == n)
                    .unwrap_or_default();
                let tangents: Vec<Vec4> = reader
                    .read_tangents()
                    .map(|ts| {
                        ts.map(|t| {
                            let xyz = (linear * Vec3::new(t[0], t[1], t[2])).normalize_or_zero();
                            let w = if (t[3] < 0.0) != mirrored { -1.0 } else { 1.0 };
                            xyz.extend(w)
                        })
                        .collect()
                    })
                    .filter(|t: &Vec<Vec4>| t.len() == n && !normals.is_empty())
                    .unwrap_or_default();
                let vertex_indices: Vec<u32> = match reader.read_indices() {
                    Some(indices) => indices.into_u32().collect(),
                    None => (0..n as u32).collect(),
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
                let material = primitive
                    .material()
                    .index()
                    .map_or(default_material, |i| first_material + i as u32);
                let mut out = Mesh {
                    name: mesh.name().unwrap_or("").to_string(),
                    positions,
                    normals,
                    uvs,
                    uvs1,
                    tangents,
                    colors,
                    indices,
                    material,
                    shading: None,
                };
                if out.normals.is_empty() {
                    // glTF 2.0 §3.7.2.1: without normals a primitive has flat normals. Each
                    // triangle gets its own vertices, which take its face normal; the
                    // model is still evaluated per pixel.
                    super::unweld(&mut out);
                }
                super::finish_mesh(&mut out).map_err(|m| fail(format!("{what}: {m}")))?;
                let maps = &scene.materials[material as usize].maps;
                if let Some(normal_map) = maps.normal
                    && out.tangents.is_empty()
                {
                    super::tangents::generate(&mut out, normal_map.tex_coord);
                }
                meshes.push(out);
            }
        }
        Ok(meshes)
    }

    /// The maps of a material: its textures as loaded (`textures` maps a glTF texture and
    /// encoding to its index in `scene.textures`), coverage and sidedness.
    fn material_maps(
        &self,
        material: &gltf::Material,
        textures: &std::collections::HashMap<(usize, TexelEncoding), u32>,
        warnings: &mut Vec<String>,
    ) -> MaterialMaps {
        let name = format!(
            "material {} ({})",
            material.index().unwrap_or(0),
            material.name().unwrap_or("")
        );
        let mut reference = |what: &str,
                             texture: gltf::Texture,
                             tex_coord: u32,
                             transform: (TextureTransform, Option<u32>),
                             encoding: TexelEncoding| {
            let index = *textures.get(&(texture.index(), encoding))?;
            let tex_coord = transform.1.unwrap_or(tex_coord);
            if tex_coord > 1 {
                warnings.push(format!(
                    "{}: {name}: its {what} texture reads TEXCOORD_{tex_coord}; only sets 0 and 1 are read, so it is left out",
                    self.path.display()
                ));
                return None;
            }
            Some(TextureRef {
                texture: index,
                tex_coord,
                transform: transform.0,
            })
        };
        let info_transform = |info: &gltf::texture::Info| {
            info.texture_transform()
                .map_or((TextureTransform::IDENTITY, None), |t| {
                    (
                        TextureTransform {
                            offset: Vec2::from(t.offset()),
                            rotation: t.rotation(),
                            scale: Vec2::from(t.scale()),
                        },
                        t.tex_coord(),
                    )
                })
        };
        let pbr = material.pbr_metallic_roughness();
        let base_color = pbr.base_color_texture().and_then(|info| {
            reference(
                "base colour",
                info.texture(),
                info.tex_coord(),
                info_transform(&info),
                TexelEncoding::Srgb8,
            )
        });
        let metallic_roughness = pbr.metallic_roughness_texture().and_then(|info| {
            reference(
                "metallic-roughness",
                info.texture(),
                info.tex_coord(),
                info_transform(&info),
                TexelEncoding::Linear8,
            )
        });
        let emission = material.emissive_texture().and_then(|info| {
            reference(
                "emissive",
                info.texture(),
                info.tex_coord(),
                info_transform(&info),
                TexelEncoding::Srgb8,
            )
        });
        let occlusion_texture = material.occlusion_texture();
        let occlusion = occlusion_texture.as_ref().and_then(|t| {
            reference(
                "occlusion",
                t.texture(),
                t.tex_coord(),
                transform_from_json(t.extension_value("KHR_texture_transform")),
                TexelEncoding::Linear8,
            )
        });
        let normal_texture = material.normal_texture();
        let normal = normal_texture.as_ref().and_then(|t| {
            reference(
                "normal",
                t.texture(),
                t.tex_coord(),
                transform_from_json(t.extension_value("KHR_texture_transform")),
                TexelEncoding::Linear8,
            )
        });
        let alpha = pbr.base_color_factor()[3];
        let textured = base_color.is_some() || metallic_roughness.is_some();
        MaterialMaps {
            base_color,
            emission,
            metallic_roughness,
            occlusion,
            occlusion_strength: occlusion_texture.map_or(1.0, |t| t.strength().clamp(0.0, 1.0)),
            normal,
            normal_scale: normal_texture.map_or(1.0, |t| t.scale()),
            pbr: textured.then(|| pbr_factors(material)),
            alpha: alpha.clamp(0.0, 1.0),
            alpha_mode: match material.alpha_mode() {
                gltf::material::AlphaMode::Opaque => AlphaMode::Opaque,
                gltf::material::AlphaMode::Mask => AlphaMode::Mask {
                    cutoff: material
                        .alpha_cutoff()
                        .filter(|c| c.is_finite() && *c >= 0.0)
                        .unwrap_or(0.5),
                },
                gltf::material::AlphaMode::Blend => AlphaMode::Blend,
            },
            double_sided: material.double_sided(),
        }
    }

    /// Loads every texture the materials in `used` read, each image once per sampler and
    /// encoding (sRGB for colours, linear for data), decoding them in parallel. Returns,
    /// per glTF texture and encoding, its index in `scene.textures`. A missing or
    /// undecodable image gives a warning and no texture (the material factors alone are
    /// used); an image outside the folders the scene may read from is an error.
    fn load_textures(
        &self,
        scene: &mut Scene,
        used: &std::collections::BTreeSet<usize>,
    ) -> Result<std::collections::HashMap<(usize, TexelEncoding), u32>, Error> {
        use rayon::prelude::*;
        use std::borrow::Cow;
        let mut wanted: std::collections::BTreeSet<(usize, TexelEncoding)> = Default::default();
        for material in self.document.materials() {
            if !used.contains(&material.index().unwrap_or(usize::MAX)) {
                continue;
            }
            let pbr = material.pbr_metallic_roughness();
            let srgb = TexelEncoding::Srgb8;
            let linear = TexelEncoding::Linear8;
            let textures = [
                pbr.base_color_texture()
                    .map(|i| (i.texture().index(), srgb)),
                material
                    .emissive_texture()
                    .map(|i| (i.texture().index(), srgb)),
                pbr.metallic_roughness_texture()
                    .map(|i| (i.texture().index(), linear)),
                material
                    .occlusion_texture()
                    .map(|t| (t.texture().index(), linear)),
                material
                    .normal_texture()
                    .map(|t| (t.texture().index(), linear)),
            ];
            wanted.extend(textures.into_iter().flatten());
        }
        let mut missing = Vec::new();
        let sampler_of = |sampler: gltf::texture::Sampler| {
            let wrap = |mode: gltf::texture::WrappingMode| match mode {
                gltf::texture::WrappingMode::ClampToEdge => Wrap::ClampToEdge,
                gltf::texture::WrappingMode::MirroredRepeat => Wrap::MirroredRepeat,
                gltf::texture::WrappingMode::Repeat => Wrap::Repeat,
            };
            Sampler {
                wrap_s: wrap(sampler.wrap_s()),
                wrap_t: wrap(sampler.wrap_t()),
                filter: match sampler.mag_filter() {
                    Some(gltf::texture::MagFilter::Nearest) => Filter::Nearest,
                    _ => Filter::Linear,
                },
            }
        };
        // Textures sharing an image, sampler and encoding share one decoded copy.
        type Key = (usize, Sampler, TexelEncoding);
        let mut keys: Vec<Key> = Vec::new();
        let mut key_of_texture: Vec<((usize, TexelEncoding), Key)> = Vec::new();
        let mut pending: Vec<(Key, String, Cow<'_, [u8]>)> = Vec::new();
        let mut undecodable: Vec<(String, String)> = Vec::new();
        for &(texture_index, encoding) in &wanted {
            let Some(texture) = self.document.textures().nth(texture_index) else {
                continue;
            };
            let image = texture.source();
            let key = (image.index(), sampler_of(texture.sampler()), encoding);
            key_of_texture.push(((texture_index, encoding), key));
            if keys.contains(&key) {
                continue;
            }
            keys.push(key);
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
                        Ok(bytes) => Cow::Owned(bytes),
                        Err(UriError::Missing) => {
                            missing.push(validate::truncate(uri).to_string());
                            continue;
                        }
                        Err(UriError::Error(e @ Error::OutsideScene { .. })) => return Err(e),
                        Err(UriError::Error(e)) => {
                            undecodable.push((name, e.to_string()));
                            continue;
                        }
                        Err(UriError::Message(m)) => {
                            undecodable.push((name, m));
                            continue;
                        }
                    }
                }
                gltf::image::Source::View { view, .. } => {
                    // Views are checked against their buffers when the file is opened.
                    let buffer = &self.buffers[view.buffer().index()];
                    Cow::Borrowed(&buffer[view.offset()..view.offset() + view.length()])
                }
            };
            match Texture::claim(&bytes, self.resources) {
                Ok(()) => pending.push((key, name, bytes)),
                Err(TextureError::TooLarge(message)) => {
                    return Err(Error::scene(self.path, format!("{name}: {message}")));
                }
                Err(TextureError::Undecodable(message)) => undecodable.push((name, message)),
            }
        }
        let decoded: Vec<(Key, String, Result<Texture, TextureError>)> = pending
            .into_par_iter()
            .map(|(key, name, bytes)| {
                let texture = Texture::decode_claimed(&bytes, &name, key.1, key.2);
                (key, name, texture)
            })
            .collect();
        let mut index_of_key = std::collections::HashMap::new();
        for (key, name, texture) in decoded {
            match texture {
                Ok(t) => {
                    scene.textures.push(t);
                    index_of_key.insert(key, scene.textures.len() as u32 - 1);
                }
                Err(TextureError::TooLarge(message)) => {
                    return Err(Error::scene(self.path, format!("{name}: {message}")));
                }
                Err(TextureError::Undecodable(message)) => undecodable.push((name, message)),
            }
        }
        for (name, message) in undecodable {
            scene.warnings.push(format!(
                "{}: {name}: {message}; using the material factors",
                self.path.display()
            ));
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
        Ok(key_of_texture
            .into_iter()
            .filter_map(|(texture, key)| Some((texture, *index_of_key.get(&key)?)))
            .collect())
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
