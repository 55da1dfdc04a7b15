//! The scene as the kernels read it: the wide tree's nodes, the triangles, vertices,
//! materials, lights, spheres, planes and textures, and the frame's uniform block.

gpu_constants! {
    SCENE_CONSTANTS;

    /// `GpuTextureSlot::texture` of a slot without a texture, `GpuFrame::environment`
    /// without an environment.
    pub const NO_TEXTURE: u32 = u32::MAX;
    /// `GpuMaterial::maps` of a uniform, opaque, two-sided material.
    pub const NO_MAPS: u32 = u32::MAX;
    /// `GpuTexture::encoding`: RGBA8, the colour sRGB-encoded.
    pub const TEXEL_SRGB8: u32 = 0;
    /// `GpuTexture::encoding`: RGBA8, linear.
    pub const TEXEL_LINEAR8: u32 = 1;
    /// `GpuTexture::encoding`: Radiance's RGBE, R, G, B, E from the lowest byte.
    pub const TEXEL_RGBE: u32 = 2;
    /// `GpuTexture::filter_mode`: GL_NEAREST.
    pub const FILTER_NEAREST: u32 = 0;
    /// `GpuTexture::filter_mode`: GL_LINEAR (bilinear).
    pub const FILTER_LINEAR: u32 = 1;
    /// `GpuMaterial::alpha_mode`: alpha ignored.
    pub const ALPHA_OPAQUE: u32 = 0;
    /// `GpuMaterial::alpha_mode`: cut out below `GpuMaterialMaps::alpha_cutoff`.
    pub const ALPHA_MASK: u32 = 1;
    /// `GpuMaterial::alpha_mode`: see-through by `1 − alpha`.
    pub const ALPHA_BLEND: u32 = 2;
    /// Texture slots of a material's maps, from `GpuMaterialMaps::first_slot`, in order.
    pub const SLOT_BASE_COLOR: u32 = 0;
    pub const SLOT_EMISSION: u32 = 1;
    pub const SLOT_METALLIC_ROUGHNESS: u32 = 2;
    pub const SLOT_OCCLUSION: u32 = 3;
    pub const SLOT_NORMAL: u32 = 4;
    /// Slots a material's maps take.
    pub const TEXTURE_SLOTS: u32 = 5;
    /// Most see-through surfaces (cut-outs, back faces of single-sided materials) a ray
    /// passes before the next surface counts as hit.
    pub const MAX_SKIPPED_SURFACES: u32 = 16;
    /// `GpuTexture::wrap_s`/`wrap_t`: GL_REPEAT.
    pub const WRAP_REPEAT: u32 = 0;
    /// `GpuTexture::wrap_s`/`wrap_t`: GL_CLAMP_TO_EDGE.
    pub const WRAP_CLAMP_TO_EDGE: u32 = 1;
    /// `GpuTexture::wrap_s`/`wrap_t`: GL_MIRRORED_REPEAT.
    pub const WRAP_MIRRORED_REPEAT: u32 = 2;

    /// Marks "no material": a vertex outside any Gouraud-shaded mesh.
    pub const NO_MATERIAL: u32 = u32::MAX;

    /// `GpuFrame::projection`: a pinhole camera.
    pub const PROJECTION_PERSPECTIVE: u32 = 0;
    /// `GpuFrame::projection`: parallel rays along `forward`.
    pub const PROJECTION_ORTHOGRAPHIC: u32 = 1;

    /// `GpuTriangle::shading`: one colour per triangle from its centroid and face normal.
    pub const SHADING_FLAT: u32 = 0;
    /// `GpuTriangle::shading`: colours evaluated at the vertices and interpolated.
    pub const SHADING_GOURAUD: u32 = 1;
    /// `GpuTriangle::shading`: normals interpolated and the model evaluated per pixel.
    pub const SHADING_PHONG: u32 = 2;

    /// `GpuFrame::specular_model`: `max(R·V, 0)^n`.
    pub const SPECULAR_PHONG: u32 = 0;
    /// `GpuFrame::specular_model`: `max(N·H, 0)^n`, what fixed-function OpenGL computes.
    pub const SPECULAR_BLINN: u32 = 1;

    /// `GpuLight::kind`: OpenGL light with `w = 0` (no attenuation, no spot).
    pub const LIGHT_GL_DIRECTIONAL: u32 = 0;
    /// `GpuLight::kind`: OpenGL positional light, optionally a spot.
    pub const LIGHT_GL_POSITIONAL: u32 = 1;
    /// `GpuLight::kind`: KHR_lights_punctual point light (inverse square with range window).
    pub const LIGHT_GLTF_POINT: u32 = 2;
    /// `GpuLight::kind`: KHR_lights_punctual spot light (point falloff times smooth cone).
    pub const LIGHT_GLTF_SPOT: u32 = 3;
    /// `GpuLight::kind`: a rectangle `position + a·area_u + b·area_v`, `a, b` in [0, 1],
    /// sampled at `samples` stratified points, attenuated like a GL positional light.
    pub const LIGHT_AREA_RECT: u32 = 4;
    /// `GpuLight::kind`: a sphere of `radius` around `position`, sampled on the disk it shows
    /// the shading point.
    pub const LIGHT_AREA_SPHERE: u32 = 5;

    /// Deepest ray tree `max_depth` may ask for; the ray stack holds one entry more.
    pub const MAX_RAY_DEPTH: u32 = 16;
    /// Most transparent surfaces a shadow ray passes through before it counts as blocked.
    pub const MAX_SHADOW_LAYERS: u32 = 16;
    /// The seed key of a shading point whose random numbers come from the pixel.
    pub const SEED_FROM_PIXEL: u32 = u32::MAX;

    /// `GpuSpecialization::sphere_count` and `plane_count` where the kernels loop to the
    /// frame's count, over the texel buffer.
    pub const COUNT_FROM_FRAME: u32 = u32::MAX;
    /// Most spheres [`GpuAnalytic`] holds.
    pub const ANALYTIC_SPHERES: usize = 8;
    /// Most planes [`GpuAnalytic`] holds.
    pub const ANALYTIC_PLANES: usize = 8;
}

gpu_struct! {
    /// One node of the GPU's compressed eight-wide BVH: five texels for eight child
    /// boxes, where a binary node takes one for its own (Ylitie, Karras and Laine,
    /// "Efficient Incoherent Ray Traversal on GPUs Through Compressed Wide BVHs", HPG 2017;
    /// obvhs's `CwBvhNode` has the same layout).
    ///
    /// Child `c`'s box is `p + q · 2^(e - 127)` on each axis for its 8-bit corners `q`
    /// (`min_x[c]`, `max_x[c]`, ...), rounded outward when the tree was built, so that it
    /// holds the child's triangles. `meta[c]` is 0 for an empty slot; for an inner child,
    /// `0b001_11000 | s`, where `s` is its slot (the traversal orders children by the ray's
    /// octant through it), and its node is `child_base` plus the number of inner children in
    /// slots below `s` (`e_imask[3]` has a bit per inner slot); for a leaf, its triangle count
    /// in unary in bits 5 to 7 and its first triangle's offset from `primitive_base` in bits 0
    /// to 4.
    #[derive(Default)]
    pub struct GpuWideNode (80 bytes) {
        /// The children's grid origin.
        pub p: [f32; 3],
        /// The grid's cell on each axis as the exponent byte of a power of two, then the mask
        /// of inner child slots.
        pub e_imask: [u8; 4],
        /// The node of the first inner child.
        pub child_base: u32,
        /// The triangle slot the leaf children's offsets count from.
        pub primitive_base: u32,
        pub meta: [u8; 8],
        pub min_x: [u8; 8],
        pub max_x: [u8; 8],
        pub min_y: [u8; 8],
        pub max_y: [u8; 8],
        pub min_z: [u8; 8],
        pub max_z: [u8; 8],
    }
}

gpu_struct! {
    /// One triangle in BVH leaf order: the positions the ray test reads, plus what the hit
    /// needs to find its vertices and material.
    #[derive(Default)]
    pub struct GpuTriangle (48 bytes) {
        pub v0: [f32; 3],
        /// Index of this triangle in scene order (into `GpuTriangleIndices`): the primitive id.
        pub scene_index: u32,
        pub v1: [f32; 3],
        pub material: u32,
        pub v2: [f32; 3],
        /// One of the `SHADING_*` constants.
        pub shading: u32,
    }
}

gpu_struct! {
    /// The three vertex indices of a triangle, in scene order (std430 packs a struct of one
    /// `uint[3]` without padding).
    #[derive(Default)]
    pub struct GpuTriangleIndices (12 bytes) {
        pub vertices: [u32; 3],
    }
}

gpu_struct! {
    /// One mesh vertex in world space.
    #[derive(Default)]
    pub struct GpuVertex (32 bytes) {
        pub position: [f32; 3],
        pub u: f32,
        /// Unit normal.
        pub normal: [f32; 3],
        pub v: f32,
    }
}

gpu_struct! {
    /// The OpenGL material with Whitted's mirror and transparency weights. Colours are
    /// linear RGB.
    #[derive(Default)]
    pub struct GpuMaterial (96 bytes) {
        pub ambient: [f32; 3],
        /// GL_SHININESS, the specular exponent.
        pub shininess: f32,
        pub diffuse: [f32; 3],
        /// Index of refraction of the material's inside.
        pub ior: f32,
        pub specular: [f32; 3],
        /// 1 to split reflection and refraction with Schlick's Fresnel term, 0 not to.
        pub fresnel: u32,
        pub emission: [f32; 3],
        /// Index into the material maps ([`GpuMaterialMaps`]), or `NO_MAPS`.
        pub maps: u32,
        /// Weight of the mirror-reflected ray.
        pub reflectivity: [f32; 3],
        /// One of the `ALPHA_*` constants.
        pub alpha_mode: u32,
        /// Weight of the refracted ray, and the tint of shadows through the material.
        pub transparency: [f32; 3],
        /// 0 when back faces are invisible to camera, reflected and refracted rays.
        pub double_sided: u32,
    }
}

gpu_struct! {
    /// What varies a material over a surface: its textures (`TEXTURE_SLOTS` of
    /// [`GpuTextureSlot`] from `first_slot`, in `SLOT_*` order), its coverage, and with
    /// `pbr`, the glTF metallic-roughness factors the OpenGL terms are derived from at
    /// each hit (the mapping of `scene::gltf::material_from_gltf`).
    #[derive(Default)]
    pub struct GpuMaterialMaps (48 bytes) {
        /// glTF's base colour factor (linear RGB); with `pbr` only.
        pub base_color: [f32; 3],
        /// Coverage, times the base-colour texture's and the vertex colour's alpha.
        pub alpha: f32,
        pub metallic: f32,
        pub roughness: f32,
        pub transmission: f32,
        /// 1 to derive the terms from the factors and textures, 0 for an OpenGL material
        /// (a base-colour texture multiplies its ambient and diffuse colours).
        pub pbr: u32,
        pub occlusion_strength: f32,
        pub normal_scale: f32,
        pub alpha_cutoff: f32,
        pub first_slot: u32,
    }
}

gpu_struct! {
    /// A texture as a material reads it: `uv' = (dot(row_u, (u, v, 1)), dot(row_v, (u, v,
    /// 1)))` from coordinate set `tex_coord` (KHR_texture_transform), then texture `texture`
    /// (`NO_TEXTURE` for an empty slot).
    #[derive(Default)]
    pub struct GpuTextureSlot (32 bytes) {
        pub row_u: [f32; 3],
        pub texture: u32,
        pub row_v: [f32; 3],
        /// 0 or 1.
        pub tex_coord: u32,
    }
}

gpu_struct! {
    /// A vertex's attributes beyond [`GpuVertex`], present for every vertex when some mesh
    /// has any (`GpuFrame::vertex_attributes`), zero where a mesh lacks one.
    #[derive(Default)]
    pub struct GpuVertexAttributes (48 bytes) {
        /// Unit tangent along +u, and the bitangent's handedness in w (0 without one).
        pub tangent: [f32; 4],
        /// Linear RGBA vertex colour (white for a mesh without one).
        pub color: [f32; 4],
        /// Texture coordinates, set 1.
        pub u1: f32,
        pub v1: f32,
        pub _pad: [u32; 2],
    }
}

gpu_struct! {
    /// One light.
    ///
    /// For `LIGHT_GL_DIRECTIONAL`, `position` is the unit direction *toward* the light.
    /// The attenuation factors apply to `LIGHT_GL_POSITIONAL` only; the cone fields to the
    /// spots: `spot_cos_cutoff` and `spot_exponent` to GL spots (`spot_cutoff_is_180`
    /// disables the cone), `cone_scale`/`cone_offset` (KHR_lights_punctual's
    /// `lightAngleScale`/`lightAngleOffset`) to glTF spots. `range` is the glTF range
    /// window, 0 for none.
    #[derive(Default)]
    pub struct GpuLight (144 bytes) {
        pub position: [f32; 3],
        /// One of the `LIGHT_*` constants.
        pub kind: u32,
        pub ambient: [f32; 3],
        pub constant_attenuation: f32,
        pub diffuse: [f32; 3],
        pub linear_attenuation: f32,
        pub specular: [f32; 3],
        pub quadratic_attenuation: f32,
        /// Unit spot axis.
        pub spot_direction: [f32; 3],
        pub spot_cos_cutoff: f32,
        pub spot_exponent: f32,
        pub range: f32,
        pub cone_scale: f32,
        pub cone_offset: f32,
        /// 1 when GL_SPOT_CUTOFF is 180 (a plain point light), 0 otherwise.
        pub spot_cutoff_is_180: u32,
        pub _pad: [u32; 3],
        /// Rectangle lights: the first edge.
        pub area_u: [f32; 3],
        /// Area lights: shadow rays (light samples) per shading point; 1 for the others.
        pub samples: u32,
        /// Rectangle lights: the second edge.
        pub area_v: [f32; 3],
        /// Sphere lights: the radius.
        pub radius: f32,
    }
}

gpu_struct! {
    /// An analytic sphere.
    #[derive(Default)]
    pub struct GpuSphere (32 bytes) {
        pub center: [f32; 3],
        pub radius: f32,
        pub material: u32,
        pub _pad: [u32; 3],
    }
}

gpu_struct! {
    /// An infinite plane `dot(normal, x) + d = 0` with a unit normal.
    #[derive(Default)]
    pub struct GpuPlane (32 bytes) {
        pub normal: [f32; 3],
        pub d: f32,
        pub material: u32,
        pub _pad: [u32; 3],
    }
}

gpu_struct! {
    /// The spheres and planes of a scene with at most [`ANALYTIC_SPHERES`] spheres, and
    /// likewise planes: a uniform buffer beside their texel buffers, which the GLSL header
    /// declares as texels (std140 would pad the structs' arrays).
    ///
    /// Every ray tests every sphere and plane, in loops that the kernels unroll when the
    /// count is a specialization constant (`GpuSpecialization::sphere_count`); at the
    /// unrolled loops' constant addresses lavapipe reads a uniform buffer once for all
    /// SIMD lanes, where it calls a function per texel fetch. Unused slots are zero.
    #[derive(Default)]
    pub struct GpuAnalytic (512 bytes) {
        pub spheres: [GpuSphere; ANALYTIC_SPHERES],
        pub planes: [GpuPlane; ANALYTIC_PLANES],
    }
}

gpu_struct! {
    /// Camera and frame parameters, the uniform buffer (std140, which lays these fields
    /// out as std430 does).
    ///
    /// The primary ray through pixel `(x, y)` at sub-pixel offset `(sx, sy)` in `[0, 1)` is
    /// built from `px = 2 (x + sx) / width - 1`, `py = 1 - 2 (y + sy) / height`:
    /// perspective: origin `eye`, direction `normalize(forward + px·right + py·up)`;
    /// orthographic: origin `eye + px·right + py·up`, direction `forward`.
    /// `right` and `up` are pre-scaled by the half extent of the image plane.
    #[derive(Default)]
    pub struct GpuFrame (192 bytes) {
        pub eye: [f32; 3],
        /// One of the `PROJECTION_*` constants.
        pub projection: u32,
        /// Unit view direction.
        pub forward: [f32; 3],
        pub width: u32,
        pub right: [f32; 3],
        pub height: u32,
        pub up: [f32; 3],
        /// Samples per pixel, at least 1.
        pub spp: u32,
        pub global_ambient: [f32; 3],
        /// 1 to trace shadow rays, 0 to light every point fully.
        pub shadows: u32,
        pub background: [f32; 3],
        /// One of the `SPECULAR_*` constants.
        pub specular_model: u32,
        pub light_count: u32,
        pub sphere_count: u32,
        pub plane_count: u32,
        /// Nodes of the binary tree, 0 without triangles (the GPU skips its tree then). It
        /// does not depend on whether the wide tree was built, so that tiles rendered on
        /// either backend hash alike.
        pub node_count: u32,
        pub vertex_count: u32,
        /// Deepest ray tree: 0 traces camera rays only.
        pub max_depth: u32,
        /// 1 when some material is transparent: shadow rays then pass through transparent
        /// occluders, tinted by their transparency.
        pub transparent_shadows: u32,
        /// 1 for GL_LIGHT_MODEL_LOCAL_VIEWER: V points from the shaded point to the eye
        /// (along the ray that arrived there); 0 for the viewer at infinity: V is
        /// `-forward` everywhere.
        pub local_viewer: u32,
        /// The BVH's root box, which the GPU tests before it reads a node.
        pub bvh_min: [f32; 3],
        /// 1 for GL_LIGHT_MODEL_TWO_SIDE: back faces are lit with the normal turned toward
        /// the viewer; 0: with their front normal.
        pub two_side: u32,
        pub bvh_max: [f32; 3],
        /// The environment's texture, or `NO_TEXTURE` for the background colour.
        pub environment: u32,
        pub environment_intensity: f32,
        /// Sine and cosine of the environment's turn about +Y.
        pub environment_sin: f32,
        pub environment_cos: f32,
        /// Distance along the view axis where camera rays start (glTF's `znear`).
        pub near: f32,
        /// Distance along the view axis where camera rays end; infinite for none.
        pub far: f32,
        /// 1 when `GpuVertexAttributes` holds every vertex's attributes, 0 when it is empty.
        pub vertex_attributes: u32,
        /// 1 when some material has see-through parts (alpha masked or blended, or single
        /// sided): rays then pass through them.
        pub see_through: u32,
        pub _pad: u32,
    }
}

gpu_struct! {
    /// One texture: its texels are `texels[first_texel ..][.. width * height]`, row-major
    /// from the top-left.
    #[derive(Default)]
    pub struct GpuTexture (32 bytes) {
        pub first_texel: u32,
        pub width: u32,
        pub height: u32,
        /// One of the `WRAP_*` constants, along u.
        pub wrap_s: u32,
        /// One of the `WRAP_*` constants, along v.
        pub wrap_t: u32,
        /// One of the `TEXEL_*` constants.
        pub encoding: u32,
        /// One of the `FILTER_*` constants.
        pub filter_mode: u32,
        pub _pad: u32,
    }
}
