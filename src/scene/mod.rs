//! The in-memory scene that every loader produces and both renderers read.
//!
//! Everything here is in world space and linear RGB. Defaults are OpenGL's, so that
//! `glLightfv`/`glMaterialfv` code ports one to one.

pub mod builtin;
pub mod gltf;
mod material;
mod obj;
mod ply;
mod polygon;
mod resources;
mod tangents;
mod texture;
pub mod toml;

use std::path::{Path, PathBuf};

use glam::{Vec2, Vec3, Vec4};

use crate::error::Error;
pub use material::{AlphaMode, Material, MaterialMaps, Pbr, TextureRef, TextureTransform};
use resources::Resources;
pub(crate) use resources::read_regular_file;
pub use resources::{
    BYTES_PER_TRIANGLE, LOADED_BYTES_PER_TEXEL, LOADED_BYTES_PER_VERTEX, MAX_IMAGE_FILE_BYTES,
    MAX_SCENE_FILE_BYTES,
};
pub(crate) use texture::TextureError;
pub use texture::{
    Filter, MAX_TEXTURE_SIDE, Sampler, TexelEncoding, Texture, Wrap, decode_texel, rgbe_encode,
    srgb_to_linear,
};

/// How [`Scene::load_with`] reads a scene file.
#[derive(Clone, Debug, Default)]
pub struct LoadOptions {
    /// Folders besides the scene's own that the files it names may come from (textures,
    /// meshes, buffers, images). Paths are resolved, `..` and symbolic links included,
    /// before they are checked.
    pub allowed_folders: Vec<PathBuf>,
    /// For a glTF scene, the camera to view it through (an index into its `cameras`);
    /// the first camera a node uses when `None`.
    pub camera: Option<usize>,
    /// Refuse, before decoding or expanding it, a scene whose textures and meshes would
    /// take more host memory than this many bytes (and always one that would take more
    /// than the process has available).
    pub max_memory: Option<u64>,
}

/// Most samples an area light may ask for.
pub const MAX_LIGHT_SAMPLES: u32 = 1024;

/// How a mesh's triangles are shaded.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ShadingMode {
    /// One colour per triangle, from its centroid and face normal.
    Flat,
    /// The model evaluated at the three vertices, colours interpolated.
    Gouraud,
    /// Normals interpolated, the model evaluated per pixel.
    #[default]
    Phong,
}

impl ShadingMode {
    pub const ALL: [ShadingMode; 3] = [ShadingMode::Flat, ShadingMode::Gouraud, ShadingMode::Phong];

    /// The name scene files and the command line use.
    pub fn name(self) -> &'static str {
        match self {
            ShadingMode::Flat => "flat",
            ShadingMode::Gouraud => "gouraud",
            ShadingMode::Phong => "phong",
        }
    }
}

/// Which specular term the model uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SpecularModel {
    /// `max(R·V, 0)^n`, the lecture's model.
    #[default]
    Phong,
    /// `max(N·H, 0)^n`, what fixed-function OpenGL computes.
    Blinn,
}

/// How the camera projects.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// A pinhole camera with the vertical field of view in degrees.
    Perspective { fov_y_deg: f32 },
    /// Parallel rays; `half_height` is half the image plane's height in world units
    /// (glTF's `ymag`). The half width follows from the image's aspect ratio.
    Orthographic { half_height: f32 },
}

/// The camera: a viewer at `eye` looking at `target`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub eye: Vec3,
    pub target: Vec3,
    pub up: Vec3,
    pub projection: Projection,
    /// Distance along the view axis where camera rays start (glTF's `znear`): nearer
    /// surfaces are not seen. 0 or more.
    pub near: f32,
    /// Distance along the view axis where camera rays end (glTF's `zfar`); infinite for
    /// none. More than `near`.
    pub far: f32,
}

impl Default for Camera {
    fn default() -> Self {
        Camera {
            eye: Vec3::new(0.0, 0.0, 5.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            projection: Projection::Perspective { fov_y_deg: 45.0 },
            near: 0.0,
            far: f32::INFINITY,
        }
    }
}

/// An equirectangular (latitude-longitude) image around the scene, seen by camera,
/// reflected and refracted rays that hit nothing. +Y is up; the image's centre column
/// looks along −Z before the rotation, which turns it about +Y.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Environment {
    /// Index into `Scene::textures`.
    pub texture: u32,
    /// Turns the image about +Y, counter-clockwise seen from above, in degrees.
    pub rotation_deg: f32,
    /// Multiplies the image's linear values.
    pub intensity: f32,
}

/// Scene-wide render settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSettings {
    /// Shading of meshes that do not choose their own.
    pub shading: ShadingMode,
    pub specular_model: SpecularModel,
    /// GL_LIGHT_MODEL_AMBIENT.
    pub global_ambient: Vec3,
    /// Colour of rays that hit nothing, where there is no environment.
    pub background: Vec3,
    /// What rays that hit nothing see: an image around the scene.
    pub environment: Option<Environment>,
    /// Trace shadow rays; without them every light reaches every point.
    pub shadows: bool,
    /// Encode PNG output as sRGB; otherwise the linear values are written as they are.
    pub srgb: bool,
    /// Deepest ray tree of reflections and refractions; 0 traces camera rays only.
    pub max_depth: u32,
    /// GL_LIGHT_MODEL_LOCAL_VIEWER: the view vector points from each shaded point to the
    /// eye. Without it, it is the camera's backward axis everywhere (OpenGL's default,
    /// the viewer at infinity).
    pub local_viewer: bool,
    /// GL_LIGHT_MODEL_TWO_SIDE: a back face is lit with its normal turned toward the
    /// viewer. Without it, it is lit with its front normal (OpenGL's default).
    pub two_side: bool,
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings {
            shading: ShadingMode::Phong,
            specular_model: SpecularModel::Phong,
            global_ambient: Vec3::splat(0.2),
            background: Vec3::ZERO,
            environment: None,
            shadows: true,
            srgb: false,
            max_depth: 5,
            local_viewer: true,
            two_side: true,
        }
    }
}

/// An OpenGL spot cone (GL_SPOT_DIRECTION, GL_SPOT_CUTOFF, GL_SPOT_EXPONENT).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spot {
    /// Unit axis of the cone.
    pub direction: Vec3,
    /// Half-angle of the cone in degrees, 0 to 90; 180 means no cone.
    pub cutoff_deg: f32,
    /// 0 to 128.
    pub exponent: f32,
}

/// What kind of light, and where.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightKind {
    /// GL_POSITION with w = 0: `direction` is the unit vector toward the light.
    Directional { direction: Vec3 },
    /// GL_POSITION with w ≠ 0: a point light, a spot when `spot.cutoff_deg` is not 180,
    /// attenuated by `1 / (constant + linear·d + quadratic·d²)`.
    Positional {
        position: Vec3,
        spot: Spot,
        constant_attenuation: f32,
        linear_attenuation: f32,
        quadratic_attenuation: f32,
    },
    /// KHR_lights_punctual point light: falls off as `window(d) / d²`, where the window
    /// is `clamp(1 − (d / range)⁴, 0, 1)²` with a range, 1 without.
    GltfPoint { position: Vec3, range: Option<f32> },
    /// KHR_lights_punctual spot light: a glTF point light times a smooth cone between the
    /// inner and outer angles (radians), squared as the extension's reference code does.
    GltfSpot {
        position: Vec3,
        /// Unit axis of the cone.
        direction: Vec3,
        inner_cone_angle: f32,
        outer_cone_angle: f32,
        range: Option<f32>,
    },
    /// An area light: many point lights spread over its shape, `samples` of them per
    /// shading point at stratified random positions, each with `1/samples` of the light
    /// and GL's attenuation. Shadow rays to them give soft shadows.
    Area {
        shape: AreaShape,
        samples: u32,
        constant_attenuation: f32,
        linear_attenuation: f32,
        quadratic_attenuation: f32,
    },
}

/// The shape of an area light. Both shapes emit to both sides.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AreaShape {
    /// The parallelogram `corner + a·edge_u + b·edge_v`, `a, b` in [0, 1].
    Rect {
        corner: Vec3,
        edge_u: Vec3,
        edge_v: Vec3,
    },
    /// A sphere, sampled on the disk it shows each shading point.
    Sphere { center: Vec3, radius: f32 },
}

/// A light with OpenGL's three colours. glTF lights put `colour × intensity` in diffuse
/// and specular and have no ambient.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    pub kind: LightKind,
    pub ambient: Vec3,
    pub diffuse: Vec3,
    pub specular: Vec3,
}

impl Default for Light {
    /// GL_LIGHT0: a white directional light along +z (toward the viewer).
    fn default() -> Self {
        Light {
            kind: LightKind::Directional { direction: Vec3::Z },
            ambient: Vec3::ZERO,
            diffuse: Vec3::ONE,
            specular: Vec3::ONE,
        }
    }
}

/// An analytic sphere.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    pub center: Vec3,
    pub radius: f32,
    /// Index into `Scene::materials`.
    pub material: u32,
}

/// An infinite plane `dot(normal, x) + d = 0` with a unit normal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    pub normal: Vec3,
    pub d: f32,
    /// Index into `Scene::materials`.
    pub material: u32,
}

/// A triangle mesh in world space. `normals` has one unit normal per position (loaders
/// fill it in with [`vertex_normals`] when the file has none); each other attribute is
/// empty or has one entry per position.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    pub name: String,
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    /// Texture coordinates, set 0 (glTF's TEXCOORD_0).
    pub uvs: Vec<Vec2>,
    /// Texture coordinates, set 1 (TEXCOORD_1).
    pub uvs1: Vec<Vec2>,
    /// Unit tangents along +u in xyz, and in w the handedness (±1) of the bitangent
    /// `cross(normal, tangent) · w` (glTF's TANGENT); what normal maps need.
    pub tangents: Vec<Vec4>,
    /// Linear RGBA vertex colours (COLOR_0): RGB multiplies the ambient and diffuse
    /// colours as the base-colour texture does, A the coverage.
    pub colors: Vec<Vec4>,
    pub indices: Vec<[u32; 3]>,
    /// Index into `Scene::materials`.
    pub material: u32,
    /// `None` uses `RenderSettings::shading`.
    pub shading: Option<ShadingMode>,
}

/// A camera a glTF file offers (`--camera index`), as its first node places it.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraChoice {
    /// The index into the file's `cameras`, which `--camera` takes.
    pub index: usize,
    pub name: Option<String>,
    /// `None` when no node uses the camera (it cannot be chosen).
    pub camera: Option<Camera>,
}

/// Everything a renderer needs to make an image.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    pub camera: Camera,
    /// The cameras of a glTF file, to choose from; empty for other scenes.
    pub cameras: Vec<CameraChoice>,
    /// Which of `cameras` `camera` is; `None` for a camera of another kind of scene or one
    /// made to frame a glTF without cameras.
    pub camera_index: Option<usize>,
    pub width: u32,
    pub height: u32,
    pub render: RenderSettings,
    /// `materials[0]` is OpenGL's default material, used by objects that name none.
    pub materials: Vec<Material>,
    pub lights: Vec<Light>,
    pub spheres: Vec<Sphere>,
    pub planes: Vec<Plane>,
    pub meshes: Vec<Mesh>,
    pub textures: Vec<Texture>,
    /// What a loader could not honour but rendered around (a missing texture, ...), for
    /// the caller to show.
    pub warnings: Vec<String>,
}

impl Default for Scene {
    fn default() -> Self {
        Scene {
            camera: Camera::default(),
            cameras: Vec::new(),
            camera_index: None,
            width: 800,
            height: 600,
            render: RenderSettings::default(),
            materials: vec![Material {
                name: "default".into(),
                ..Material::default()
            }],
            lights: Vec::new(),
            spheres: Vec::new(),
            planes: Vec::new(),
            meshes: Vec::new(),
            textures: Vec::new(),
            warnings: Vec::new(),
        }
    }
}

/// Axis-aligned bounds of a set of points; empty when `min > max`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    pub min: Vec3,
    pub max: Vec3,
}

impl Bounds {
    pub const EMPTY: Bounds = Bounds {
        min: Vec3::splat(f32::INFINITY),
        max: Vec3::splat(f32::NEG_INFINITY),
    };

    pub fn is_empty(&self) -> bool {
        self.min.cmpgt(self.max).any()
    }

    pub fn extend(&mut self, p: Vec3) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
    }

    pub fn center(&self) -> Vec3 {
        0.5 * (self.min + self.max)
    }
}

impl Scene {
    /// Loads a scene, choosing the loader by extension: `.toml`, `.gltf` or `.glb`. The
    /// files it names must lie in its folder.
    pub fn load(path: &Path) -> Result<Scene, Error> {
        Scene::load_with(path, &LoadOptions::default())
    }

    /// Loads a scene as [`Scene::load`] does, with `options`.
    pub fn load_with(path: &Path, options: &LoadOptions) -> Result<Scene, Error> {
        match extension(path).as_deref() {
            Some("toml") if options.camera.is_some() => Err(Error::scene(
                path,
                "a TOML scene has one camera: choosing one is for glTF files",
            )),
            Some("toml") => toml::load(path, options),
            Some("gltf" | "glb") => gltf::load(path, options),
            Some("obj" | "ply") if options.camera.is_some() => Err(Error::scene(
                path,
                "an OBJ or PLY file has no cameras: choosing one is for glTF files",
            )),
            Some("obj") => obj::load(path, options),
            Some("ply") => ply::load(path, options),
            _ => Err(Error::scene(
                path,
                "unknown scene format (expected .toml, .gltf, .glb, .obj or .ply)",
            )),
        }
    }

    /// Surrounds the scene with the equirectangular image in `file` (Radiance HDR,
    /// OpenEXR, PNG or JPEG), turned `rotation_deg` about +Y and scaled by `intensity`:
    /// what rays that hit nothing see, in place of the background colour.
    pub fn set_environment(
        &mut self,
        file: &Path,
        rotation_deg: f32,
        intensity: f32,
    ) -> Result<(), Error> {
        if !(intensity.is_finite() && intensity >= 0.0 && rotation_deg.is_finite()) {
            return Err(Error::scene(
                file,
                format!(
                    "environment intensity {intensity} must be finite and not negative, its rotation {rotation_deg} finite"
                ),
            ));
        }
        let bytes = read_regular_file(file, MAX_IMAGE_FILE_BYTES)?;
        let name = file.display().to_string();
        let texture = Texture::decode(&bytes, &name, Sampler::ENVIRONMENT, TexelEncoding::Rgbe)
            .map_err(|m| Error::scene(file, m))?;
        self.textures.push(texture);
        self.render.environment = Some(Environment {
            texture: self.textures.len() as u32 - 1,
            rotation_deg,
            intensity,
        });
        Ok(())
    }

    /// Number of texels over all textures.
    pub fn texel_count(&self) -> u64 {
        self.textures
            .iter()
            .map(|t| t.width as u64 * t.height as u64)
            .sum()
    }

    /// Number of triangles over all meshes.
    pub fn triangle_count(&self) -> usize {
        self.meshes.iter().map(|m| m.indices.len()).sum()
    }

    /// Bounds of the finite geometry: mesh vertices and spheres (planes are infinite).
    pub fn bounds(&self) -> Bounds {
        let mut bounds = Bounds::EMPTY;
        for mesh in &self.meshes {
            for &p in &mesh.positions {
                bounds.extend(p);
            }
        }
        for sphere in &self.spheres {
            bounds.extend(sphere.center - Vec3::splat(sphere.radius));
            bounds.extend(sphere.center + Vec3::splat(sphere.radius));
        }
        bounds
    }

    /// Checks every invariant the renderers rely on. `source` names the scene in messages.
    pub fn validate(&self, source: &Path) -> Result<(), Error> {
        let fail = |message: String| Err(Error::scene(source, message));
        if self.width == 0 || self.height == 0 {
            return fail(format!(
                "image size {}x{} must be at least 1x1",
                self.width, self.height
            ));
        }
        let c = &self.camera;
        if !(c.eye.is_finite() && c.target.is_finite() && c.up.is_finite()) {
            return fail("camera: non-finite number".into());
        }
        let view = c.target - c.eye;
        if view.length_squared() == 0.0 {
            return fail("camera: eye and target are the same point".into());
        }
        if c.up.cross(view).length_squared()
            <= 1e-12 * view.length_squared() * c.up.length_squared()
        {
            return fail("camera: up is parallel to the view direction (or zero)".into());
        }
        match c.projection {
            Projection::Perspective { fov_y_deg } => {
                if !(fov_y_deg > 0.0 && fov_y_deg < 180.0) {
                    return fail(format!(
                        "camera: fov_y_deg {fov_y_deg} must be between 0 and 180 (exclusive)"
                    ));
                }
            }
            Projection::Orthographic { half_height } => {
                if !(half_height > 0.0 && half_height.is_finite()) {
                    return fail(format!(
                        "camera: half_height {half_height} must be positive"
                    ));
                }
            }
        }
        if !(c.near >= 0.0 && c.near.is_finite() && c.far > c.near) {
            return fail(format!(
                "camera: near {} and far {} must satisfy 0 <= near < far",
                c.near, c.far
            ));
        }
        let r = &self.render;
        if let Some(e) = &r.environment {
            if e.texture as usize >= self.textures.len() {
                return fail("render: environment texture index out of range".into());
            }
            if !(e.intensity.is_finite() && e.intensity >= 0.0 && e.rotation_deg.is_finite()) {
                return fail(
                    "render: environment intensity must be finite and not negative, its rotation finite"
                        .into(),
                );
            }
        }
        if !(r.global_ambient.is_finite() && r.background.is_finite()) {
            return fail("render: non-finite colour".into());
        }
        if r.max_depth > crate::abi::MAX_RAY_DEPTH {
            return fail(format!(
                "render: max_depth {} is more than {}",
                r.max_depth,
                crate::abi::MAX_RAY_DEPTH
            ));
        }
        for (i, t) in self.textures.iter().enumerate() {
            let texels = t.width as u64 * t.height as u64;
            if t.width == 0 || t.height == 0 || texels != t.texels.len() as u64 {
                return fail(format!(
                    "texture {i} ({}): {} texels for {}x{}",
                    t.name,
                    t.texels.len(),
                    t.width,
                    t.height
                ));
            }
        }
        for (i, m) in self.materials.iter().enumerate() {
            validate_material(m)
                .or_else(|message| fail(format!("material {i} ({}): {message}", m.name)))?;
            if m.maps
                .textures()
                .any(|t| t.texture as usize >= self.textures.len() || t.tex_coord > 1)
            {
                return fail(format!(
                    "material {i} ({}): texture index or coordinate set out of range",
                    m.name
                ));
            }
        }
        for (i, l) in self.lights.iter().enumerate() {
            validate_light(l).or_else(|message| fail(format!("light {i}: {message}")))?;
        }
        let material_count = self.materials.len() as u32;
        for (i, s) in self.spheres.iter().enumerate() {
            validate_sphere(s, material_count)
                .or_else(|message| fail(format!("sphere {i}: {message}")))?;
        }
        for (i, p) in self.planes.iter().enumerate() {
            validate_plane(p, material_count)
                .or_else(|message| fail(format!("plane {i}: {message}")))?;
        }
        for (i, m) in self.meshes.iter().enumerate() {
            validate_mesh(m, material_count)
                .or_else(|message| fail(format!("mesh {i} ({}): {message}", m.name)))?;
        }
        Ok(())
    }
}

/// A material's numbers: finite, shininess, reflectivity and transparency not negative,
/// ior positive.
pub(crate) fn validate_material(m: &Material) -> Result<(), String> {
    if !(m.ambient.is_finite()
        && m.diffuse.is_finite()
        && m.specular.is_finite()
        && m.emission.is_finite()
        && m.shininess.is_finite()
        && m.reflectivity.is_finite()
        && m.transparency.is_finite()
        && m.ior.is_finite())
    {
        return Err("non-finite number".into());
    }
    if m.shininess < 0.0 {
        return Err(format!("shininess {} is negative", m.shininess));
    }
    if m.reflectivity.min_element() < 0.0 || m.transparency.min_element() < 0.0 {
        return Err("reflectivity and transparency must not be negative".into());
    }
    if m.ior <= 0.0 {
        return Err(format!("ior {} must be positive", m.ior));
    }
    let maps = &m.maps;
    let transforms_finite = maps.textures().all(|t| {
        t.transform.offset.is_finite()
            && t.transform.scale.is_finite()
            && t.transform.rotation.is_finite()
    });
    let pbr_finite = maps.pbr.is_none_or(|p| {
        p.base_color.is_finite()
            && p.metallic.is_finite()
            && p.roughness.is_finite()
            && p.transmission.is_finite()
    });
    if !(transforms_finite
        && pbr_finite
        && maps.occlusion_strength.is_finite()
        && maps.normal_scale.is_finite())
    {
        return Err("non-finite number".into());
    }
    if !(0.0..=1.0).contains(&maps.alpha) {
        return Err(format!("alpha {} must be between 0 and 1", maps.alpha));
    }
    if let AlphaMode::Mask { cutoff } = maps.alpha_mode
        && !(cutoff.is_finite() && cutoff >= 0.0)
    {
        return Err(format!("alpha cutoff {cutoff} must not be negative"));
    }
    Ok(())
}

pub(crate) fn validate_sphere(s: &Sphere, material_count: u32) -> Result<(), String> {
    if !(s.center.is_finite() && s.radius.is_finite()) {
        return Err("non-finite number".into());
    }
    if s.radius <= 0.0 {
        return Err(format!("radius {} must be positive", s.radius));
    }
    if s.material >= material_count {
        return Err(format!("material index {} out of range", s.material));
    }
    Ok(())
}

pub(crate) fn validate_plane(p: &Plane, material_count: u32) -> Result<(), String> {
    if !(p.normal.is_finite() && p.d.is_finite()) {
        return Err("non-finite number".into());
    }
    if (p.normal.length() - 1.0).abs() > 1e-4 {
        return Err("normal is not a unit vector".into());
    }
    if p.material >= material_count {
        return Err(format!("material index {} out of range", p.material));
    }
    Ok(())
}

pub(crate) fn validate_light(l: &Light) -> Result<(), String> {
    if !(l.ambient.is_finite() && l.diffuse.is_finite() && l.specular.is_finite()) {
        return Err("non-finite colour".into());
    }
    match l.kind {
        LightKind::Directional { direction } => {
            if !direction.is_finite() || direction.length_squared() == 0.0 {
                return Err("direction must be finite and non-zero".into());
            }
        }
        LightKind::Positional {
            position,
            spot,
            constant_attenuation,
            linear_attenuation,
            quadratic_attenuation,
        } => {
            let attenuation = [
                constant_attenuation,
                linear_attenuation,
                quadratic_attenuation,
            ];
            if !position.is_finite()
                || !spot.direction.is_finite()
                || !spot.cutoff_deg.is_finite()
                || !spot.exponent.is_finite()
            {
                return Err("non-finite number".into());
            }
            validate_spot(&spot)?;
            validate_attenuation(attenuation)?;
        }
        LightKind::Area {
            shape,
            samples,
            constant_attenuation,
            linear_attenuation,
            quadratic_attenuation,
        } => {
            let attenuation = [
                constant_attenuation,
                linear_attenuation,
                quadratic_attenuation,
            ];
            let finite = match shape {
                AreaShape::Rect {
                    corner,
                    edge_u,
                    edge_v,
                } => corner.is_finite() && edge_u.is_finite() && edge_v.is_finite(),
                AreaShape::Sphere { center, radius } => center.is_finite() && radius.is_finite(),
            };
            if !finite {
                return Err("non-finite number".into());
            }
            validate_attenuation(attenuation)?;
            match shape {
                AreaShape::Rect { edge_u, edge_v, .. }
                    if edge_u.cross(edge_v).length_squared() == 0.0 =>
                {
                    return Err("rect edges are zero or parallel".into());
                }
                AreaShape::Sphere { radius, .. } if radius <= 0.0 => {
                    return Err(format!("radius {radius} must be positive"));
                }
                _ => {}
            }
            if samples == 0 || samples > MAX_LIGHT_SAMPLES {
                return Err(format!(
                    "samples {samples} must be between 1 and {}",
                    MAX_LIGHT_SAMPLES
                ));
            }
        }
        LightKind::GltfPoint { position, range } => {
            if !position.is_finite() || range.is_some_and(|r| !(r.is_finite() && r > 0.0)) {
                return Err("position and range must be finite, range positive".into());
            }
        }
        LightKind::GltfSpot {
            position,
            direction,
            inner_cone_angle,
            outer_cone_angle,
            range,
        } => {
            let finite = position.is_finite()
                && direction.is_finite()
                && inner_cone_angle.is_finite()
                && outer_cone_angle.is_finite();
            if !finite || range.is_some_and(|r| !(r.is_finite() && r > 0.0)) {
                return Err("non-finite number or non-positive range".into());
            }
        }
    }
    Ok(())
}

/// GL's three attenuation factors: finite, none negative, not all zero.
pub(crate) fn validate_attenuation(attenuation: [f32; 3]) -> Result<(), String> {
    if attenuation.iter().any(|a| !a.is_finite()) {
        return Err("non-finite attenuation factor".into());
    }
    if attenuation.iter().any(|&a| a < 0.0) {
        return Err("attenuation factors must not be negative".into());
    }
    if attenuation.iter().all(|&a| a == 0.0) {
        return Err("attenuation factors are all zero (infinite light)".into());
    }
    Ok(())
}

/// GL_SPOT_CUTOFF in [0, 90] or exactly 180, GL_SPOT_EXPONENT in [0, 128].
pub(crate) fn validate_spot(spot: &Spot) -> Result<(), String> {
    if !((0.0..=90.0).contains(&spot.cutoff_deg) || spot.cutoff_deg == 180.0) {
        return Err(format!(
            "spot_cutoff {} is outside [0, 90] and not 180",
            spot.cutoff_deg
        ));
    }
    if !(0.0..=128.0).contains(&spot.exponent) {
        return Err(format!(
            "spot_exponent {} is outside [0, 128]",
            spot.exponent
        ));
    }
    if spot.cutoff_deg != 180.0 && spot.direction.length_squared() == 0.0 {
        return Err("spot_direction is zero".into());
    }
    Ok(())
}

pub(crate) fn validate_mesh(m: &Mesh, material_count: u32) -> Result<(), String> {
    if m.material >= material_count {
        return Err(format!("material index {} out of range", m.material));
    }
    if m.normals.len() != m.positions.len() {
        return Err(format!(
            "{} normals for {} positions",
            m.normals.len(),
            m.positions.len()
        ));
    }
    let n = m.positions.len();
    let attributes = [
        ("uvs", m.uvs.len()),
        ("uvs1", m.uvs1.len()),
        ("tangents", m.tangents.len()),
        ("colors", m.colors.len()),
    ];
    for (name, len) in attributes {
        if len != 0 && len != n {
            return Err(format!("{len} {name} for {n} positions"));
        }
    }
    if let Some(i) = m.uvs.iter().chain(&m.uvs1).position(|uv| !uv.is_finite()) {
        return Err(format!("uv {i} is not finite"));
    }
    if let Some(i) = m.tangents.iter().position(|t| !t.is_finite()) {
        return Err(format!("tangent {i} is not finite"));
    }
    if let Some(i) = m.colors.iter().position(|c| !c.is_finite()) {
        return Err(format!("colour {i} is not finite"));
    }
    validate_mesh_indices(m)
}

/// Per-vertex normals as Gouraud defined them: the normalised sum of the normals of the
/// faces around each vertex, each face weighted by its area (the unnormalised cross
/// product). A vertex on no face gets +z.
pub fn vertex_normals(positions: &[Vec3], indices: &[[u32; 3]]) -> Vec<Vec3> {
    let mut sums = vec![Vec3::ZERO; positions.len()];
    for tri in indices {
        let [a, b, c] = tri.map(|i| positions[i as usize]);
        let face = (b - a).cross(c - a);
        for &i in tri {
            sums[i as usize] += face;
        }
    }
    sums.into_iter()
        .map(|n| n.try_normalize().unwrap_or(Vec3::Z))
        .collect()
}

/// Drops triangles with zero area (or repeated indices): they can never be hit and have
/// no normal. Returns how many were dropped.
pub fn drop_degenerate_triangles(mesh: &mut Mesh) -> usize {
    let before = mesh.indices.len();
    let positions = &mesh.positions;
    mesh.indices.retain(|tri| {
        let [a, b, c] = tri.map(|i| positions[i as usize]);
        let area2 = (b - a).cross(c - a).length_squared();
        area2 > 0.0 && area2.is_finite()
    });
    before - mesh.indices.len()
}

/// A scene of the meshes of a file that has neither camera nor lights (OBJ, PLY), made
/// by `meshes` from the file's bytes: framed from the front and a little above and lit
/// by the headlight, as a glTF without them is, with sRGB output. The file named is read
/// as the glTF and TOML loaders read theirs (a link to it from another folder is fine);
/// the files it names go through the scene's [`Resources`].
pub(crate) fn mesh_file_scene(
    path: &Path,
    options: &LoadOptions,
    meshes: impl FnOnce(&Path, &[u8], &Resources, &mut Scene) -> Result<Vec<Mesh>, Error>,
) -> Result<Scene, Error> {
    let mut scene = Scene::default();
    scene.render.srgb = true;
    let resources = Resources::for_scene(path, options)?;
    let bytes = read_regular_file(path, MAX_SCENE_FILE_BYTES)?;
    scene.meshes = meshes(path, &bytes, &resources, &mut scene)?;
    scene.camera = gltf::framing_camera(&scene.bounds(), 45.0);
    scene.lights.push(gltf::headlight(&scene.camera));
    scene.validate(path)?;
    Ok(scene)
}

/// The lower-case extension of a file name, by which loaders are chosen.
pub(crate) fn extension(path: &Path) -> Option<String> {
    path.extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
}

/// Gives every triangle corner its own vertex, so that each triangle can have its own
/// normals (a mesh without normals is flat, in glTF). Indices out of range are left for
/// [`finish_mesh`] to report.
pub(crate) fn unweld(mesh: &mut Mesh) {
    let n = mesh.positions.len();
    if mesh.indices.iter().flatten().any(|&i| i as usize >= n) {
        return;
    }
    fn expand<T: Copy>(values: &mut Vec<T>, indices: &[[u32; 3]]) {
        if !values.is_empty() {
            *values = indices
                .iter()
                .flatten()
                .map(|&i| values[i as usize])
                .collect();
        }
    }
    expand(&mut mesh.positions, &mesh.indices);
    expand(&mut mesh.normals, &mesh.indices);
    expand(&mut mesh.uvs, &mesh.indices);
    expand(&mut mesh.uvs1, &mesh.indices);
    expand(&mut mesh.tangents, &mesh.indices);
    expand(&mut mesh.colors, &mesh.indices);
    let corners = mesh.indices.len() as u32 * 3;
    mesh.indices = (0..corners / 3)
        .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
        .collect();
    debug_assert_eq!(mesh.positions.len() as u32, corners);
}

/// Normalises a mesh that came from a loader: validates indices and positions, drops
/// degenerate triangles, fills in missing normals, and renormalises given ones.
pub(crate) fn finish_mesh(mesh: &mut Mesh) -> Result<(), String> {
    validate_mesh_indices(mesh)?;
    drop_degenerate_triangles(mesh);
    if mesh.normals.is_empty() {
        mesh.normals = vertex_normals(&mesh.positions, &mesh.indices);
    } else {
        for n in &mut mesh.normals {
            *n = n.try_normalize().unwrap_or(Vec3::Z);
        }
    }
    Ok(())
}

/// Finite positions and normals, as many normals as positions (or none), indices in range.
fn validate_mesh_indices(mesh: &Mesh) -> Result<(), String> {
    if let Some(i) = mesh.positions.iter().position(|p| !p.is_finite()) {
        return Err(format!("position {i} is not finite"));
    }
    let n = mesh.positions.len() as u32;
    if let Some((t, tri)) = mesh
        .indices
        .iter()
        .enumerate()
        .find(|(_, tri)| tri.iter().any(|&i| i >= n))
    {
        return Err(format!(
            "triangle {t} has index {tri:?} out of range for {n} vertices"
        ));
    }
    if !mesh.normals.is_empty() && mesh.normals.len() != mesh.positions.len() {
        return Err(format!(
            "{} normals for {} positions",
            mesh.normals.len(),
            mesh.positions.len()
        ));
    }
    if let Some(i) = mesh.normals.iter().position(|p| !p.is_finite()) {
        return Err(format!("normal {i} is not finite"));
    }
    Ok(())
}

/// A UV sphere of `slices` segments around the axis and `stacks` from pole to pole, with
/// exact normals (as gluSphere makes it).
pub fn uv_sphere(center: Vec3, radius: f32, slices: u32, stacks: u32) -> Mesh {
    let mut mesh = Mesh::default();
    for j in 0..=stacks {
        let theta = std::f32::consts::PI * j as f32 / stacks as f32;
        for i in 0..=slices {
            let phi = std::f32::consts::TAU * i as f32 / slices as f32;
            let n = Vec3::new(
                theta.sin() * phi.cos(),
                theta.cos(),
                -theta.sin() * phi.sin(),
            );
            mesh.positions.push(center + radius * n);
            mesh.normals.push(n);
            mesh.uvs.push(Vec2::new(
                i as f32 / slices as f32,
                j as f32 / stacks as f32,
            ));
        }
    }
    let row = slices + 1;
    for j in 0..stacks {
        for i in 0..slices {
            let a = j * row + i;
            let b = a + row;
            mesh.indices.push([a, b, a + 1]);
            mesh.indices.push([a + 1, b, b + 1]);
        }
    }
    drop_degenerate_triangles(&mut mesh);
    mesh
}
