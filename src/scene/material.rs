//! The material: OpenGL's terms with Whitted's weights, and the textures that vary them
//! over a surface.

use glam::{Vec2, Vec3};

/// The OpenGL material (GL_AMBIENT, GL_DIFFUSE, GL_SPECULAR, GL_SHININESS, GL_EMISSION).
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    pub name: String,
    pub ambient: Vec3,
    pub diffuse: Vec3,
    pub specular: Vec3,
    /// Specular exponent, 0 or more (OpenGL allows up to 128; more is accepted).
    pub shininess: f32,
    pub emission: Vec3,
    /// Weight of the mirror-reflected ray (Whitted).
    pub reflectivity: Vec3,
    /// Weight of the refracted ray, and the tint of shadows cast through the material.
    pub transparency: Vec3,
    /// Index of refraction of the inside, relative to the outside.
    pub ior: f32,
    /// Split reflection and refraction with Schlick's approximation of Fresnel's terms.
    pub fresnel: bool,
    /// The textures over the surface (meshes only: spheres and planes have no texture
    /// coordinates), its coverage, and which faces are seen.
    pub maps: MaterialMaps,
}

impl Default for Material {
    fn default() -> Self {
        Material {
            name: String::new(),
            ambient: Vec3::splat(0.2),
            diffuse: Vec3::splat(0.8),
            specular: Vec3::ZERO,
            shininess: 0.0,
            emission: Vec3::ZERO,
            reflectivity: Vec3::ZERO,
            transparency: Vec3::ZERO,
            ior: 1.5,
            fresnel: false,
            maps: MaterialMaps::NONE,
        }
    }
}

/// A material's textures (glTF 2.0's material inputs), its coverage (alpha) and sidedness.
/// Every texture is optional; without any the material is OpenGL's, uniform.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MaterialMaps {
    /// A colour texture (sRGB) that multiplies the ambient and diffuse colours, or with
    /// `pbr`, the base colour every term derives from. Its alpha multiplies `alpha`.
    pub base_color: Option<TextureRef>,
    /// A colour texture (sRGB) that multiplies the emission.
    pub emission: Option<TextureRef>,
    /// glTF's metallic-roughness texture (linear): metalness in B and roughness in G
    /// multiply `pbr`'s factors before the terms are derived. Used only with `pbr`.
    pub metallic_roughness: Option<TextureRef>,
    /// glTF's occlusion texture (linear): the ambient terms are scaled by
    /// `1 + occlusion_strength · (R − 1)`.
    pub occlusion: Option<TextureRef>,
    pub occlusion_strength: f32,
    /// A tangent-space normal map (linear, glTF's convention: +X right, +Y up, +Z out),
    /// its X and Y scaled by `normal_scale`.
    pub normal: Option<TextureRef>,
    pub normal_scale: f32,
    /// The metallic-roughness parameters the OpenGL terms came from; with it, textures
    /// that vary them derive the terms per texel by the same mapping
    /// (`crate::scene::gltf::material_from_gltf`). `None` for OpenGL materials.
    pub pbr: Option<Pbr>,
    /// Coverage in [0, 1], times the base-colour texture's alpha and the vertex colour's.
    pub alpha: f32,
    pub alpha_mode: AlphaMode,
    /// Whether both faces are seen. A single-sided material's back faces are invisible to
    /// camera, reflected and refracted rays (glTF's back-face culling); they still cast
    /// shadows.
    pub double_sided: bool,
}

impl MaterialMaps {
    /// No textures, opaque, both faces seen: an OpenGL material.
    pub const NONE: MaterialMaps = MaterialMaps {
        base_color: None,
        emission: None,
        metallic_roughness: None,
        occlusion: None,
        occlusion_strength: 1.0,
        normal: None,
        normal_scale: 1.0,
        pbr: None,
        alpha: 1.0,
        alpha_mode: AlphaMode::Opaque,
        double_sided: true,
    };

    /// Whether the surface varies or has anything but full, two-sided coverage: what the
    /// renderers read beyond the OpenGL terms.
    pub fn is_some(&self) -> bool {
        *self != MaterialMaps::NONE
    }

    /// Every texture the material reads.
    pub fn textures(&self) -> impl Iterator<Item = TextureRef> {
        [
            self.base_color,
            self.emission,
            self.metallic_roughness,
            self.occlusion,
            self.normal,
        ]
        .into_iter()
        .flatten()
    }
}

impl Default for MaterialMaps {
    fn default() -> Self {
        MaterialMaps::NONE
    }
}

/// glTF's metallic-roughness parameters (the factors; textures multiply them).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pbr {
    /// Linear RGB.
    pub base_color: Vec3,
    pub metallic: f32,
    pub roughness: f32,
    /// KHR_materials_transmission's factor.
    pub transmission: f32,
}

/// The OpenGL terms a set of metallic-roughness parameters maps onto ([`Pbr::terms`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PbrTerms {
    pub ambient: Vec3,
    pub diffuse: Vec3,
    pub specular: Vec3,
    pub shininess: f32,
    pub reflectivity: Vec3,
    pub transparency: Vec3,
}

impl Pbr {
    /// The OpenGL terms of these parameters (metalness and roughness clamped to [0, 1]):
    /// - `ambient = base`;
    /// - `diffuse = base · (1 − metallic · (1 − roughness))`: a smooth metal has no
    ///   diffuse lobe, and a rough one scatters its colour as broadly as a diffuse
    ///   surface does;
    /// - `specular = mix(0.04, base, metallic) · (1 − roughness)`: the Fresnel
    ///   reflectance at normal incidence, fading as the highlight spreads into the
    ///   diffuse term;
    /// - `shininess = clamp(2 / α² − 2, 0, 128)` with `α = roughness²`, the Phong
    ///   exponent whose lobe matches a Beckmann distribution of that roughness (Walter
    ///   et al. 2007);
    /// - `reflectivity = base · metallic · (1 − roughness)`: smooth metals are mirrors
    ///   tinted by their colour, rough ones scatter rather than reflect;
    /// - `transparency = base · transmission` (KHR_materials_transmission).
    ///
    /// The glTF loader maps a material's factors with it, and the CPU renderer a
    /// textured point's values (`shaders/shading.glsl` mirrors it as `pbr_terms`).
    pub fn terms(&self) -> PbrTerms {
        let base = self.base_color;
        let metallic = self.metallic.clamp(0.0, 1.0);
        let roughness = self.roughness.clamp(0.0, 1.0);
        let alpha = roughness * roughness;
        let shininess = if alpha > 0.0 {
            (2.0 / (alpha * alpha) - 2.0).clamp(0.0, 128.0)
        } else {
            128.0
        };
        let smooth = 1.0 - roughness;
        PbrTerms {
            ambient: base,
            diffuse: base * (1.0 - metallic * smooth),
            specular: Vec3::splat(0.04).lerp(base, metallic) * smooth,
            shininess,
            reflectivity: base * metallic * smooth,
            transparency: base * self.transmission,
        }
    }
}

/// How coverage (alpha) shows (glTF's `alphaMode`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AlphaMode {
    /// Alpha is ignored: the surface is opaque.
    Opaque,
    /// A cut-out: where alpha is below the cutoff the surface is not there, for every
    /// ray (camera, shadow, reflected and refracted); elsewhere it is opaque.
    Mask { cutoff: f32 },
    /// See-through: a ray sees `alpha` of the surface and `1 − alpha` of what is behind
    /// it, straight on (no refraction); light reaching through it is scaled by
    /// `1 − alpha`.
    Blend,
}

/// A texture as a material reads it: which texture, from which set of texture
/// coordinates, moved how.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextureRef {
    /// Index into `Scene::textures`.
    pub texture: u32,
    /// The mesh's texture coordinate set: 0 (`Mesh::uvs`) or 1 (`Mesh::uvs1`).
    pub tex_coord: u32,
    pub transform: TextureTransform,
}

impl TextureRef {
    /// Texture `texture` read at the first coordinate set as it is.
    pub const fn new(texture: u32) -> TextureRef {
        TextureRef {
            texture,
            tex_coord: 0,
            transform: TextureTransform::IDENTITY,
        }
    }
}

/// KHR_texture_transform: `uv' = T(offset) · R(rotation) · S(scale) · uv`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextureTransform {
    pub offset: Vec2,
    /// Radians, counter-clockwise in UV space.
    pub rotation: f32,
    pub scale: Vec2,
}

impl TextureTransform {
    pub const IDENTITY: TextureTransform = TextureTransform {
        offset: Vec2::ZERO,
        rotation: 0.0,
        scale: Vec2::ONE,
    };

    /// The two rows of the affine map: `u' = rows[0] · (u, v, 1)`, `v' = rows[1] · (u, v, 1)`.
    /// The rotation is the extension's reference matrix (its GLSL `mat3` is column-major).
    pub fn rows(&self) -> [[f32; 3]; 2] {
        let (sin, cos) = self.rotation.sin_cos();
        let s = self.scale;
        [
            [cos * s.x, sin * s.y, self.offset.x],
            [-sin * s.x, cos * s.y, self.offset.y],
        ]
    }
}
