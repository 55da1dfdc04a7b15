//! A [`Scene`] turned into the flat arrays both renderers read: exactly the buffers the
//! GPU backend uploads, so that the CPU reference traverses and shades the same data.
//! The one exception is the tree: the GPU traverses a compressed eight-wide BVH built
//! with the CPU's binary one ([`PreparedScene::wide_nodes`]), and reads the triangles in
//! its leaf order ([`PreparedScene::gpu_triangles`]).

use std::time::Duration;

use crate::abi::*;
use crate::bvh::eight::Bvh8;
use crate::bvh::{self, BvhNode, BvhPreset};
use crate::error::{Error, Setting};
use crate::scene::{AreaShape, LightKind, Projection, Scene, ShadingMode, SpecularModel, Wrap};

/// A rectangle of the frame, in pixels: columns `x0..x1`, rows `y0..y1`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Crop {
    pub x0: u32,
    pub y0: u32,
    pub x1: u32,
    pub y1: u32,
}

impl Crop {
    pub fn width(&self) -> u32 {
        self.x1 - self.x0
    }

    pub fn height(&self) -> u32 {
        self.y1 - self.y0
    }

    /// Tile `index` of `count`: the frame split into `count` bands of whole rows, band
    /// `i` covering rows `floor(i·H/count)` to `floor((i+1)·H/count)`.
    pub fn tile(index: u32, count: u32, width: u32, height: u32) -> Result<Crop, Error> {
        if count == 0 || index >= count || count > height {
            return Err(Error::setting(
                Setting::Tile,
                format!(
                    "{index}/{count}: needs {index} < {count} and {count} at most the {height} rows"
                ),
            ));
        }
        let row = |i: u32| (i as u64 * height as u64 / count as u64) as u32;
        Ok(Crop {
            x0: 0,
            y0: row(index),
            x1: width,
            y1: row(index + 1),
        })
    }
}

/// Settings of one render that are not part of the scene.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RenderOptions {
    /// Overrides the scene's image width.
    pub width: Option<u32>,
    /// Overrides the scene's image height.
    pub height: Option<u32>,
    /// Shades every mesh this way, whatever the scene says.
    pub shading: Option<ShadingMode>,
    /// Samples per pixel; `None` or 1 traces one ray through each pixel centre.
    pub spp: Option<u32>,
    /// Overrides the scene's `max_depth` of reflected and refracted rays.
    pub max_depth: Option<u32>,
    /// Renders only this part of the frame (pixels keep their place in the whole frame,
    /// so tiles put together equal the whole render).
    pub crop: Option<Crop>,
    /// Refuse, before allocating, a frame buffer and BVH estimated to need more host
    /// memory than this many bytes.
    pub max_memory: Option<u64>,
    pub bvh_preset: BvhPreset,
    /// Only the GPU traces this scene: the CPU's eight-wide tree is not built, which
    /// saves its memory (about 34 bytes a triangle) and its build. CPU traversals still
    /// work, through the binary tree.
    pub gpu_only: bool,
    /// Only the CPU traces this scene: the GPU's wide tree is not built, which saves its
    /// collapse (about an eighth of a second a million triangles on two cores) and 12 bytes a
    /// triangle. The GPU backend refuses such a scene.
    pub cpu_only: bool,
}

/// The scene as flat, GPU-ready arrays.
#[derive(Clone, Debug, Default)]
pub struct PreparedScene {
    pub frame: GpuFrame,
    pub nodes: Vec<BvhNode>,
    /// The GPU's tree over the same triangles ([`GpuWideNode`]).
    pub wide_nodes: Vec<GpuWideNode>,
    /// For each triangle slot of `wide_nodes`' leaves, the slot in `triangles` holding it.
    pub wide_slots: Vec<u32>,
    /// Node groups the GPU's traversal stack holds: the wide tree's depth.
    pub wide_depth: u32,
    /// `nodes` collapsed to eight children a node, for single rays on the CPU; `None`
    /// where the tree does not collapse or was not wanted (`RenderOptions::gpu_only`).
    pub bvh8: Option<Bvh8>,
    /// In BVH leaf order: a leaf's `first` indexes this array.
    pub triangles: Vec<GpuTriangle>,
    /// In scene order (`GpuTriangle::scene_index`).
    pub triangle_indices: Vec<GpuTriangleIndices>,
    pub vertices: Vec<GpuVertex>,
    /// Per vertex: the material of its Gouraud-shaded mesh, or `NO_MATERIAL`.
    pub vertex_materials: Vec<u32>,
    pub materials: Vec<GpuMaterial>,
    pub lights: Vec<GpuLight>,
    pub spheres: Vec<GpuSphere>,
    pub planes: Vec<GpuPlane>,
    pub textures: Vec<GpuTexture>,
    /// Every texture's texels, linear RGBA (alpha unused).
    pub texels: Vec<[f32; 4]>,
    /// Traversal stack entries the BVH needs.
    pub bvh_depth: u32,
    /// Wall time of the CPU's trees: the binary BVH's build and flattening, and its
    /// eight-wide collapse (where made).
    pub bvh_build_time: Duration,
    /// Wall time of the GPU's trees: the binary BVH's build and flattening (which the GPU
    /// backend prepares too, and whose build the fast presets convert the wide tree from),
    /// and the wide tree's; zero for a scene prepared for the CPU only.
    pub wide_build_time: Duration,
    /// The preset the tree was built with (`Auto` resolved by the triangle count).
    pub bvh_preset: BvhPreset,
    /// The part of the frame to render; the whole frame unless a crop was asked for.
    pub crop: Crop,
}

/// Host bytes a pixel of the frame takes: the linear buffer (12), the GPU read-back
/// (16) and the encoded image (up to 8).
pub const FRAME_BYTES_PER_PIXEL: u64 = 36;
/// Host bytes a triangle takes while the BVH is built and flattened (the loaded mesh,
/// obvhs's boxes, sort keys and nodes, then our triangle, index and node arrays),
/// measured as the peak RSS growth of `specula info` on the million-triangle sample
/// (272 bytes), rounded up.
pub const BVH_BYTES_PER_TRIANGLE: u64 = 300;

/// Largest frame buffer, in pixels, any backend accepts (a 32k × 32k image).
pub const MAX_PIXELS: u64 = 1 << 30;
/// Largest sample count per pixel.
pub const MAX_SPP: u32 = 1 << 16;

impl PreparedScene {
    /// Wall time of the trees the GPU backend (`gpu`) or the CPU backend traverses.
    pub fn tree_build_time(&self, gpu: bool) -> Duration {
        if gpu {
            self.wide_build_time
        } else {
            self.bvh_build_time
        }
    }

    pub fn width(&self) -> u32 {
        self.frame.width
    }

    pub fn height(&self) -> u32 {
        self.frame.height
    }

    /// The triangles in the wide tree's leaf order, as the GPU reads them. The GPU
    /// backend gathers them into its upload without this copy; it is for tools and tests.
    pub fn gpu_triangles(&self) -> Vec<GpuTriangle> {
        self.wide_slots
            .iter()
            .map(|&slot| self.triangles[slot as usize])
            .collect()
    }

    /// Whether any vertex needs the Gouraud pass.
    pub fn has_gouraud(&self) -> bool {
        self.vertex_materials.iter().any(|&m| m != NO_MATERIAL)
    }
}

/// Flattens `scene` for rendering with `options`.
pub fn prepare(scene: &Scene, options: &RenderOptions) -> Result<PreparedScene, Error> {
    let width = options.width.unwrap_or(scene.width);
    let height = options.height.unwrap_or(scene.height);
    check_frame_size(width, height)?;
    let spp = options.spp.unwrap_or(1);
    let max_depth = options.max_depth.unwrap_or(scene.render.max_depth);
    let full = Crop {
        x0: 0,
        y0: 0,
        x1: width,
        y1: height,
    };
    let crop = options.crop.unwrap_or(full);
    if crop.x0 >= crop.x1 || crop.y0 >= crop.y1 || crop.x1 > width || crop.y1 > height {
        return Err(Error::setting(
            Setting::Crop,
            format!(
                "{},{},{},{} must be a non-empty rectangle inside the {width}x{height} frame",
                crop.x0, crop.y0, crop.x1, crop.y1
            ),
        ));
    }
    if max_depth > MAX_RAY_DEPTH {
        return Err(Error::setting(
            Setting::MaxDepth,
            format!("{max_depth} is more than {MAX_RAY_DEPTH}"),
        ));
    }
    if spp == 0 || spp > MAX_SPP {
        return Err(Error::setting(
            Setting::Spp,
            format!("{spp} must be between 1 and {MAX_SPP}"),
        ));
    }

    if let Some(limit) = options.max_memory {
        let pixels = crop.width() as u64 * crop.height() as u64;
        let frame_bytes = pixels * FRAME_BYTES_PER_PIXEL;
        let bvh_bytes = scene.triangle_count() as u64 * BVH_BYTES_PER_TRIANGLE;
        if frame_bytes + bvh_bytes > limit {
            return Err(Error::MemoryLimit {
                frame_mib: frame_bytes >> 20,
                pixels,
                bvh_mib: bvh_bytes >> 20,
                triangles: scene.triangle_count(),
                total_mib: (frame_bytes + bvh_bytes) >> 20,
                limit_mib: limit >> 20,
            });
        }
    }
    let vertex_count: usize = scene.meshes.iter().map(|m| m.positions.len()).sum();
    let triangle_count = scene.triangle_count();
    if vertex_count as u64 >= u32::MAX as u64 || triangle_count as u64 >= u32::MAX as u64 {
        return Err(Error::Parameter(format!(
            "the scene has {vertex_count} vertices and {triangle_count} triangles; at most 2^32 - 1 of each"
        )));
    }
    // The BVH is built from the triangles' corners alone, before the other arrays exist:
    // the builder's own memory is the peak of the whole preparation.
    let mut positions = Vec::with_capacity(triangle_count);
    for mesh in &scene.meshes {
        positions.extend(
            mesh.indices
                .iter()
                .map(|tri| tri.map(|i| mesh.positions[i as usize])),
        );
    }
    let flat = bvh::build(&positions, options.bvh_preset, !options.cpu_only)?;
    let collapse_start = std::time::Instant::now();
    let bvh8 = if options.gpu_only {
        None
    } else {
        Bvh8::collapse(&flat.nodes)
    };
    let bvh_build_time = flat.build_time + collapse_start.elapsed();
    let wide_build_time = if options.cpu_only {
        Duration::ZERO
    } else {
        flat.build_time + flat.wide_time
    };
    let mut vertices = Vec::with_capacity(vertex_count);
    let mut vertex_materials = Vec::with_capacity(vertex_count);
    let mut triangle_indices = Vec::with_capacity(triangle_count);
    let mut tri_material_shading = Vec::with_capacity(triangle_count);
    for mesh in &scene.meshes {
        let shading = options
            .shading
            .or(mesh.shading)
            .unwrap_or(scene.render.shading);
        let base = vertices.len() as u32;
        for (i, (&p, &n)) in mesh.positions.iter().zip(&mesh.normals).enumerate() {
            let uv = mesh.uvs.get(i).copied().unwrap_or_default();
            vertices.push(GpuVertex {
                position: p.into(),
                u: uv.x,
                normal: n.into(),
                v: uv.y,
            });
            vertex_materials.push(if shading == ShadingMode::Gouraud {
                mesh.material
            } else {
                NO_MATERIAL
            });
        }
        for tri in &mesh.indices {
            triangle_indices.push(GpuTriangleIndices {
                vertices: tri.map(|i| base + i),
            });
            tri_material_shading.push((mesh.material, shading_constant(shading)));
        }
    }
    let triangles = flat
        .primitive_order
        .iter()
        .map(|&i| {
            let [v0, v1, v2] = positions[i as usize];
            let (material, shading) = tri_material_shading[i as usize];
            GpuTriangle {
                v0: v0.into(),
                scene_index: i,
                v1: v1.into(),
                material,
                v2: v2.into(),
                shading,
            }
        })
        .collect();

    let wide_slots = wide_slots(&flat);
    let prepared = PreparedScene {
        frame: GpuFrame {
            max_depth,
            transparent_shadows: scene
                .materials
                .iter()
                .any(|m| m.transparency.max_element() > 0.0)
                as u32,
            ..frame(scene, width, height, spp, &flat, vertices.len())
        },
        bvh8,
        wide_slots,
        wide_depth: flat.wide.depth,
        wide_nodes: flat.wide.nodes,
        nodes: flat.nodes,
        triangles,
        triangle_indices,
        vertices,
        vertex_materials,
        materials: scene
            .materials
            .iter()
            .map(|m| GpuMaterial {
                ambient: m.ambient.into(),
                shininess: m.shininess,
                diffuse: m.diffuse.into(),
                ior: m.ior,
                specular: m.specular.into(),
                fresnel: m.fresnel as u32,
                emission: m.emission.into(),
                reflectivity: m.reflectivity.into(),
                transparency: m.transparency.into(),
                texture: m.texture.unwrap_or(NO_TEXTURE),
                ..GpuMaterial::default()
            })
            .collect(),
        lights: scene.lights.iter().map(gpu_light).collect(),
        spheres: scene
            .spheres
            .iter()
            .map(|s| GpuSphere {
                center: s.center.into(),
                radius: s.radius,
                material: s.material,
                _pad: [0; 3],
            })
            .collect(),
        planes: scene
            .planes
            .iter()
            .map(|p| GpuPlane {
                normal: p.normal.into(),
                d: p.d,
                material: p.material,
                _pad: [0; 3],
            })
            .collect(),
        textures: gpu_textures(scene),
        texels: scene
            .textures
            .iter()
            .flat_map(|t| t.texels.iter().map(|c| [c.x, c.y, c.z, 1.0]))
            .collect(),
        bvh_depth: flat.depth,
        bvh_build_time,
        wide_build_time,
        bvh_preset: options.bvh_preset.resolve(triangle_count),
        crop,
    };
    Ok(prepared)
}

fn gpu_textures(scene: &Scene) -> Vec<GpuTexture> {
    let wrap = |w: Wrap| match w {
        Wrap::Repeat => WRAP_REPEAT,
        Wrap::ClampToEdge => WRAP_CLAMP_TO_EDGE,
        Wrap::MirroredRepeat => WRAP_MIRRORED_REPEAT,
    };
    let mut first_texel = 0;
    scene
        .textures
        .iter()
        .map(|t| {
            let g = GpuTexture {
                first_texel,
                width: t.width,
                height: t.height,
                wrap_s: wrap(t.wrap_s),
                wrap_t: wrap(t.wrap_t),
                _pad: [0; 3],
            };
            first_texel += t.width * t.height;
            g
        })
        .collect()
}

/// Refuses sizes that are zero or whose frame buffer cannot be allocated.
pub fn check_frame_size(width: u32, height: u32) -> Result<(), Error> {
    if width == 0 || height == 0 {
        return Err(Error::Parameter(format!(
            "image size {width}x{height}: width and height must be at least 1"
        )));
    }
    let pixels = width as u64 * height as u64;
    if pixels > MAX_PIXELS {
        return Err(Error::Parameter(format!(
            "image size {width}x{height} is {pixels} pixels, more than the {MAX_PIXELS} supported"
        )));
    }
    // The linear frame buffer (12 bytes a pixel) and the encoded image (up to 8).
    let bytes = pixels * 20;
    if let Some(available) = available_memory().filter(|&a| bytes > a) {
        return Err(Error::Parameter(format!(
            "image size {width}x{height} needs {} MiB of frame buffer, more than the {} MiB of memory available",
            bytes >> 20,
            available >> 20
        )));
    }
    Ok(())
}

/// `MemAvailable` from `/proc/meminfo`, where there is one.
fn available_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

fn shading_constant(mode: ShadingMode) -> u32 {
    match mode {
        ShadingMode::Flat => SHADING_FLAT,
        ShadingMode::Gouraud => SHADING_GOURAUD,
        ShadingMode::Phong => SHADING_PHONG,
    }
}

fn frame(
    scene: &Scene,
    width: u32,
    height: u32,
    spp: u32,
    bvh: &bvh::FlatBvh,
    vertex_count: usize,
) -> GpuFrame {
    let c = &scene.camera;
    let forward = (c.target - c.eye).normalize();
    let right = forward.cross(c.up).normalize();
    let up = right.cross(forward);
    let aspect = width as f32 / height as f32;
    let (projection, half_height) = match c.projection {
        Projection::Perspective { fov_y_deg } => {
            (PROJECTION_PERSPECTIVE, (0.5 * fov_y_deg.to_radians()).tan())
        }
        Projection::Orthographic { half_height } => (PROJECTION_ORTHOGRAPHIC, half_height),
    };
    let r = &scene.render;
    let root = bvh.nodes.first().copied().unwrap_or_default();
    GpuFrame {
        eye: c.eye.into(),
        projection,
        forward: forward.into(),
        width,
        right: (right * half_height * aspect).into(),
        height,
        up: (up * half_height).into(),
        spp,
        global_ambient: r.global_ambient.into(),
        shadows: r.shadows as u32,
        background: r.background.into(),
        specular_model: match r.specular_model {
            SpecularModel::Phong => SPECULAR_PHONG,
            SpecularModel::Blinn => SPECULAR_BLINN,
        },
        light_count: scene.lights.len() as u32,
        sphere_count: scene.spheres.len() as u32,
        plane_count: scene.planes.len() as u32,
        node_count: bvh.nodes.len() as u32,
        vertex_count: vertex_count as u32,
        max_depth: 0,
        transparent_shadows: 0,
        _pad: 0,
        bvh_min: root.aabb_min,
        _pad_min: 0,
        bvh_max: root.aabb_max,
        _pad_max: 0,
    }
}

/// For each triangle slot of the wide tree, a slot of the binary tree's leaves holding the
/// same input triangle (with spatial splits a triangle fills several of each).
fn wide_slots(bvh: &bvh::FlatBvh) -> Vec<u32> {
    let inputs = bvh
        .primitive_order
        .iter()
        .copied()
        .max()
        .map_or(0, |m| m as usize + 1);
    let mut slot_of_input = vec![u32::MAX; inputs];
    for (slot, &input) in bvh.primitive_order.iter().enumerate() {
        slot_of_input[input as usize] = slot as u32;
    }
    bvh.wide
        .primitive_order
        .iter()
        .map(|&input| slot_of_input[input as usize])
        .collect()
}

fn gpu_light(light: &crate::scene::Light) -> GpuLight {
    let mut g = GpuLight {
        ambient: light.ambient.into(),
        diffuse: light.diffuse.into(),
        specular: light.specular.into(),
        constant_attenuation: 1.0,
        spot_cutoff_is_180: 1,
        spot_direction: [0.0, 0.0, -1.0],
        spot_cos_cutoff: -1.0,
        samples: 1,
        ..GpuLight::default()
    };
    match light.kind {
        LightKind::Directional { direction } => {
            g.kind = LIGHT_GL_DIRECTIONAL;
            g.position = direction.normalize().into();
        }
        LightKind::Positional {
            position,
            spot,
            constant_attenuation,
            linear_attenuation,
            quadratic_attenuation,
        } => {
            g.kind = LIGHT_GL_POSITIONAL;
            g.position = position.into();
            g.constant_attenuation = constant_attenuation;
            g.linear_attenuation = linear_attenuation;
            g.quadratic_attenuation = quadratic_attenuation;
            g.spot_cutoff_is_180 = (spot.cutoff_deg == 180.0) as u32;
            g.spot_direction = spot.direction.normalize_or_zero().into();
            g.spot_cos_cutoff = spot.cutoff_deg.to_radians().cos();
            g.spot_exponent = spot.exponent;
        }
        LightKind::Area {
            shape,
            samples,
            constant_attenuation,
            linear_attenuation,
            quadratic_attenuation,
        } => {
            g.samples = samples;
            g.constant_attenuation = constant_attenuation;
            g.linear_attenuation = linear_attenuation;
            g.quadratic_attenuation = quadratic_attenuation;
            match shape {
                AreaShape::Rect {
                    corner,
                    edge_u,
                    edge_v,
                } => {
                    g.kind = LIGHT_AREA_RECT;
                    g.position = corner.into();
                    g.area_u = edge_u.into();
                    g.area_v = edge_v.into();
                }
                AreaShape::Sphere { center, radius } => {
                    g.kind = LIGHT_AREA_SPHERE;
                    g.position = center.into();
                    g.radius = radius;
                }
            }
        }
        LightKind::GltfPoint { position, range } => {
            g.kind = LIGHT_GLTF_POINT;
            g.position = position.into();
            g.range = range.unwrap_or(0.0);
        }
        LightKind::GltfSpot {
            position,
            direction,
            inner_cone_angle,
            outer_cone_angle,
            range,
        } => {
            g.kind = LIGHT_GLTF_SPOT;
            g.position = position.into();
            g.range = range.unwrap_or(0.0);
            g.spot_direction = direction.normalize_or_zero().into();
            // KHR_lights_punctual's reference: lightAngleScale and lightAngleOffset.
            let cos_outer = outer_cone_angle.cos();
            let scale = 1.0 / (inner_cone_angle.cos() - cos_outer).max(0.001);
            g.cone_scale = scale;
            g.cone_offset = -cos_outer * scale;
        }
    }
    g
}
