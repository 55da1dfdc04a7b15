//! A [`Scene`] turned into the flat arrays both renderers read: exactly the buffers the
//! GPU backend uploads, so that the CPU reference traverses and shades the same data.
//! The one exception is the tree: the GPU traverses a compressed eight-wide BVH built
//! with the CPU's binary one ([`PreparedScene::wide_nodes`]), and reads the triangles in
//! its leaf order ([`PreparedScene::gpu_triangles`]).

mod convert;
mod options;

use std::time::Duration;

use crate::abi::*;
use crate::bvh::eight::Bvh8;
use crate::bvh::{self, BvhNode, BvhPreset};
use crate::error::Error;
use crate::scene::{Scene, ShadingMode};
use convert::{frame, gpu_light, gpu_materials, gpu_textures, shading_constant, wide_slots};

pub use options::{Crop, MAX_PIXELS, RenderOptions};

/// The scene as flat, GPU-ready arrays.
#[derive(Clone, Debug, Default)]
pub struct PreparedScene {
    pub(crate) frame: GpuFrame,
    pub(crate) nodes: Vec<BvhNode>,
    /// The GPU's tree over the same triangles ([`GpuWideNode`]).
    pub(crate) wide_nodes: Vec<GpuWideNode>,
    /// For each triangle slot of `wide_nodes`' leaves, the slot in `triangles` holding it.
    pub(crate) wide_slots: Vec<u32>,
    /// Node groups the GPU's traversal stack holds: the wide tree's depth.
    pub(crate) wide_depth: u32,
    /// `nodes` collapsed to eight children a node, for single rays on the CPU; `None`
    /// where the tree does not collapse or was not wanted (`RenderOptions::gpu_only`).
    pub(crate) bvh8: Option<Bvh8>,
    /// In BVH leaf order: a leaf's `first` indexes this array.
    pub(crate) triangles: Vec<GpuTriangle>,
    /// In scene order (`GpuTriangle::scene_index`).
    pub(crate) triangle_indices: Vec<GpuTriangleIndices>,
    pub(crate) vertices: Vec<GpuVertex>,
    /// Per vertex: the material of its Gouraud-shaded mesh, or `NO_MATERIAL`.
    pub(crate) vertex_materials: Vec<u32>,
    pub(crate) materials: Vec<GpuMaterial>,
    pub(crate) lights: Vec<GpuLight>,
    pub(crate) spheres: Vec<GpuSphere>,
    pub(crate) planes: Vec<GpuPlane>,
    pub(crate) textures: Vec<GpuTexture>,
    /// Each texture's texels, a word each in its texture's encoding, shared with the
    /// scene's textures; the GPU uploads them one after another (`GpuTexture::first_texel`).
    pub(crate) texels: Vec<std::sync::Arc<[u32]>>,
    /// For the materials with maps (`GpuMaterial::maps`).
    pub(crate) material_maps: Vec<GpuMaterialMaps>,
    pub(crate) texture_slots: Vec<GpuTextureSlot>,
    /// One per vertex when some mesh has tangents, vertex colours or a second set of
    /// texture coordinates; empty otherwise.
    pub(crate) vertex_attributes: Vec<GpuVertexAttributes>,
    /// Traversal stack entries the BVH needs.
    pub(crate) bvh_depth: u32,
    /// Wall time of the CPU's trees: the binary BVH's build and flattening, and its
    /// eight-wide collapse (where made).
    pub(crate) bvh_build_time: Duration,
    /// Wall time of the GPU's trees: the binary BVH's build and flattening (which the GPU
    /// backend prepares too, and whose build the fast presets convert the wide tree from),
    /// and the wide tree's; zero for a scene prepared for the CPU only.
    pub(crate) wide_build_time: Duration,
    /// The preset the tree was built with (`Auto` resolved by the triangle count).
    pub(crate) bvh_preset: BvhPreset,
    /// The part of the frame to render; the whole frame unless a crop was asked for.
    pub(crate) crop: Crop,
}

/// The trees of a prepared scene, for reports (`specula info`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TreeStats {
    /// Nodes of the binary tree and its depth in inner nodes.
    pub binary_nodes: usize,
    pub binary_depth: u32,
    /// Nodes of the GPU's eight-wide tree (none for a scene prepared for the CPU only)
    /// and its depth.
    pub wide_nodes: usize,
    pub wide_depth: u32,
    /// Bytes of the GPU's tree and of its triangles as uploaded.
    pub wide_bytes: u64,
    pub wide_triangle_bytes: u64,
    /// Whether the CPU's eight-wide tree was built.
    pub cpu_wide: bool,
    /// The preset the trees were built with (`Auto` resolved).
    pub preset: BvhPreset,
    /// Wall time of the CPU's trees and of the GPU's.
    pub cpu_build: Duration,
    pub gpu_build: Duration,
}

impl PreparedScene {
    /// Wall time of the trees the GPU backend (`gpu`) or the CPU backend traverses.
    pub fn tree_build_time(&self, gpu: bool) -> Duration {
        if gpu {
            self.wide_build_time
        } else {
            self.bvh_build_time
        }
    }

    /// The image's size in pixels.
    pub fn width(&self) -> u32 {
        self.frame.width
    }

    pub fn height(&self) -> u32 {
        self.frame.height
    }

    /// The part of the frame a render makes.
    pub fn crop(&self) -> Crop {
        self.crop
    }

    /// Samples per pixel.
    pub fn spp(&self) -> u32 {
        self.frame.spp
    }

    /// Triangles and vertices of every mesh.
    pub fn triangle_count(&self) -> usize {
        self.triangle_indices.len()
    }

    pub fn vertex_count(&self) -> usize {
        self.vertices.len()
    }

    /// What the trees hold, and how long they took.
    pub fn trees(&self) -> TreeStats {
        TreeStats {
            binary_nodes: self.nodes.len(),
            binary_depth: self.bvh_depth,
            wide_nodes: self.wide_nodes.len(),
            wide_depth: self.wide_depth,
            wide_bytes: size_of_val(self.wide_nodes.as_slice()) as u64,
            wide_triangle_bytes: (self.wide_slots.len() * size_of::<GpuTriangle>()) as u64,
            cpu_wide: self.bvh8.is_some(),
            preset: self.bvh_preset,
            cpu_build: self.bvh_build_time,
            gpu_build: self.wide_build_time,
        }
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

/// Flattens `scene` for rendering with `options`, after checking every invariant the
/// backends rely on ([`Scene::validate`]): a scene built or changed in code is either
/// prepared or refused with an error that names what is wrong.
pub fn prepare(scene: &Scene, options: &RenderOptions) -> Result<PreparedScene, Error> {
    scene.validate(std::path::Path::new("the scene"))?;
    let settings = options::Settings::of(scene, options)?;
    let (width, height, spp, max_depth, crop) = (
        settings.width,
        settings.height,
        settings.spp,
        settings.max_depth,
        settings.crop,
    );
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
    let has_attributes = scene
        .meshes
        .iter()
        .any(|m| !(m.tangents.is_empty() && m.colors.is_empty() && m.uvs1.is_empty()));
    let mut vertex_attributes = Vec::with_capacity(if has_attributes { vertex_count } else { 0 });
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
            if has_attributes {
                let uv1 = mesh.uvs1.get(i).copied().unwrap_or_default();
                vertex_attributes.push(GpuVertexAttributes {
                    tangent: mesh.tangents.get(i).copied().unwrap_or_default().into(),
                    color: mesh
                        .colors
                        .get(i)
                        .copied()
                        .unwrap_or(glam::Vec4::ONE)
                        .into(),
                    u1: uv1.x,
                    v1: uv1.y,
                    _pad: [0; 2],
                });
            }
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
    let (materials, material_maps, texture_slots) = gpu_materials(scene);
    // Blended surfaces and cut-outs pass light as transparent ones do: shadow rays through
    // them walk their layers.
    let transparent_shadows = scene.materials.iter().any(|m| {
        m.transparency.max_element() > 0.0 || m.maps.alpha_mode != crate::scene::AlphaMode::Opaque
    });
    let see_through = materials
        .iter()
        .any(|m| m.alpha_mode != ALPHA_OPAQUE || m.double_sided == 0);
    let prepared = PreparedScene {
        frame: GpuFrame {
            max_depth,
            transparent_shadows: transparent_shadows as u32,
            vertex_attributes: has_attributes as u32,
            see_through: see_through as u32,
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
        materials,
        material_maps,
        texture_slots,
        vertex_attributes,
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
        texels: scene.textures.iter().map(|t| t.texels.clone()).collect(),
        bvh_depth: flat.depth,
        bvh_build_time,
        wide_build_time,
        bvh_preset: options.bvh_preset.resolve(triangle_count),
        crop,
    };
    Ok(prepared)
}
