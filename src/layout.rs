//! Every `#[repr(C)]` struct that crosses to the GPU, and the constants both sides share.
//!
//! This module is the one source of truth for what the shaders read. `build.rs` includes it
//! and hands [`shader_defines`] to glslang as macro definitions, so a binding number or
//! workgroup size cannot drift between Rust and GLSL; `shaders/common.glsl` declares the
//! structs field by field in the same order, and `tests/layout.rs` checks the offsets
//! against the compiled SPIR-V.
//!
//! All structs follow std430 rules with explicit padding: every `vec3` is followed by a
//! scalar so that it occupies one 16-byte slot.

use bytemuck::{Pod, Zeroable};

/// Descriptor binding of the uniform [`GpuFrame`].
pub const BINDING_FRAME: u32 = 0;
/// Descriptor binding of the `[GpuWideNode]` texel buffer. The scene's read-only arrays
/// are texel buffers ([`crate::gpu::pipeline::texel_format`]); the outputs, the rays and
/// the vertex colours storage buffers.
pub const BINDING_NODES: u32 = 1;
/// Descriptor binding of the `[GpuTriangle]` texel buffer, in the wide BVH's leaf order
/// (`PreparedScene::gpu_triangles`).
pub const BINDING_TRIANGLES: u32 = 2;
/// Descriptor binding of the `[GpuTriangleIndices]` texel buffer (in scene order).
pub const BINDING_TRIANGLE_INDICES: u32 = 3;
/// Descriptor binding of the `[GpuVertex]` texel buffer.
pub const BINDING_VERTICES: u32 = 4;
/// Descriptor binding of the `[u32]` per-vertex material buffer of the Gouraud pass.
pub const BINDING_VERTEX_MATERIALS: u32 = 5;
/// Descriptor binding of the `[GpuMaterial]` texel buffer.
pub const BINDING_MATERIALS: u32 = 6;
/// Descriptor binding of the `[GpuLight]` texel buffer.
pub const BINDING_LIGHTS: u32 = 7;
/// Descriptor binding of the `[GpuSphere]` texel buffer.
pub const BINDING_SPHERES: u32 = 8;
/// Descriptor binding of the `[GpuPlane]` texel buffer.
pub const BINDING_PLANES: u32 = 9;
/// Descriptor binding of the per-vertex Gouraud colours, `[vec4; 2]` (front, back) per vertex.
pub const BINDING_VERTEX_COLORS: u32 = 10;
/// Descriptor binding of the output image, one linear RGBA `vec4` per pixel.
pub const BINDING_OUTPUT: u32 = 11;
/// Descriptor binding of the `[GpuRay]` input of the trace kernel (benchmarks).
pub const BINDING_RAYS: u32 = 12;
/// Descriptor binding of the `[GpuRayHit]` output of the trace kernel.
pub const BINDING_RAY_HITS: u32 = 13;
/// Descriptor binding of the `[GpuTexture]` texel buffer.
pub const BINDING_TEXTURES: u32 = 14;
/// Descriptor binding of every texture's texels, one linear RGBA `vec4` each (lavapipe
/// has no descriptor indexing, so all textures share one buffer and are filtered by hand).
pub const BINDING_TEXELS: u32 = 15;
/// Descriptor binding of the uniform [`GpuAnalytic`]: the spheres and planes of a scene
/// with few of them, read at the addresses of unrolled loops.
pub const BINDING_ANALYTIC: u32 = 16;
/// Number of descriptor bindings in the one descriptor set.
pub const BINDING_COUNT: u32 = 17;

/// Workgroup width of the render kernel: lavapipe's subgroup size of 8. render.comp maps
/// each SIMD batch of eight invocations to a 4 × 2 block of pixels, for an 8 × 8
/// workgroup only.
pub const RENDER_WORKGROUP_WIDTH: u32 = 8;
/// Workgroup height of the render kernel.
pub const RENDER_WORKGROUP_HEIGHT: u32 = 8;
const _: () = assert!(
    RENDER_WORKGROUP_WIDTH == 8 && RENDER_WORKGROUP_HEIGHT == 8,
    "render.comp maps 4 x 2 pixel blocks within an 8 x 8 workgroup"
);
/// Workgroup size of the per-vertex Gouraud pass.
pub const VERTEX_WORKGROUP_SIZE: u32 = 64;
/// Workgroup size of the trace kernel (and of the layout kernel, dispatched as it is).
pub const TRACE_WORKGROUP_SIZE: u32 = 64;
/// Consecutive rays one invocation of the trace kernel walks the tree with as a packet.
pub const TRACE_PACKET: u32 = 4;
/// `GpuTile::origin_y` of the trace kernel for refilled invocations (`TraceScheme`).
pub const TRACE_REFILLED: u32 = 0;
/// Rays a refilled invocation of the trace kernel takes at most (32 to 64 of a long
/// list): enough that its lanes rarely wait for one another at the end, few enough that
/// a long list's workgroups reach every core of a large host.
pub const TRACE_REFILLED_RAYS: u32 = 64;
/// `GpuRayHit::walk` of a ray the trace kernel walked alone.
pub const WALK_ALONE: u32 = 1;
/// `GpuRayHit::walk` of a ray walked in a packet of [`TRACE_PACKET`].
pub const WALK_PACKET: u32 = 2;
/// `GpuRayHit::walk` of a ray walked by a refilled invocation.
pub const WALK_REFILLED: u32 = 3;
/// Trace-kernel mode (`GpuTile::height`): closest hit, writing t, kind and index.
pub const TRACE_CLOSEST: u32 = 0;
/// Trace-kernel mode: any hit, writing kind 1 for blocked rays and 0 for free ones.
pub const TRACE_ANY: u32 = 1;
/// Specialization constant id of the traversal stack size.
pub const SPEC_STACK_SIZE: u32 = 0;
/// Specialization constant id: whether any reflected or refracted ray can be traced.
pub const SPEC_FEATURE_WHITTED: u32 = 1;
/// Specialization constant id: whether the scene has area lights.
pub const SPEC_FEATURE_AREA_LIGHTS: u32 = 2;
/// Specialization constant id: whether any material is textured.
pub const SPEC_FEATURE_TEXTURES: u32 = 3;
/// Specialization constant id: whether shadow rays pass through transparent surfaces.
pub const SPEC_FEATURE_TRANSPARENT_SHADOWS: u32 = 4;
/// Specialization constant id: whether the render kernel writes an output beside the
/// image (`GpuTile::aov`) rather than the image itself.
pub const SPEC_FEATURE_AOV: u32 = 5;
/// Specialization constant id: whether any mesh is shaded Gouraud (the vertex colours).
pub const SPEC_FEATURE_GOURAUD: u32 = 6;
/// Specialization constant id: whether the scene has spheres or planes.
pub const SPEC_FEATURE_ANALYTIC: u32 = 7;
/// Specialization constant id: the scene's sphere count where [`GpuAnalytic`] holds its
/// spheres (at most [`ANALYTIC_SPHERES`]), else [`COUNT_FROM_FRAME`].
pub const SPEC_SPHERE_COUNT: u32 = 8;
/// Specialization constant id: the scene's plane count where [`GpuAnalytic`] holds its
/// planes (at most [`ANALYTIC_PLANES`]), else [`COUNT_FROM_FRAME`].
pub const SPEC_PLANE_COUNT: u32 = 9;
/// Specialization constant id: entries of the render kernel's ray stack, the scene's
/// `max_depth` plus one.
pub const SPEC_RAY_STACK_SIZE: u32 = 10;
/// `SPEC_SPHERE_COUNT`, `SPEC_PLANE_COUNT`: the kernels loop to the frame's count, over
/// the texel buffer.
pub const COUNT_FROM_FRAME: u32 = u32::MAX;
/// Most spheres [`GpuAnalytic`] holds.
pub const ANALYTIC_SPHERES: usize = 8;
/// Most planes [`GpuAnalytic`] holds.
pub const ANALYTIC_PLANES: usize = 8;
/// Deepest BVH either traversal accepts; the GPU stack is sized from the real depth, the CPU
/// keeps a fixed array of this size.
pub const MAX_BVH_DEPTH: usize = 256;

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

/// Most samples an area light may ask for.
pub const MAX_LIGHT_SAMPLES: u32 = 1024;
/// `Surface::seed_key` when the shading point's random numbers come from the pixel.
pub const SEED_FROM_PIXEL: u32 = u32::MAX;

/// `GpuTile::aov`: the rendered colour.
pub const AOV_COLOR: u32 = 0;
/// `GpuTile::aov`: distance along the pixel-centre camera ray to the first hit (0 for
/// none), in every channel.
pub const AOV_DEPTH: u32 = 1;
/// `GpuTile::aov`: the shading normal at the first hit, facing the camera (0 for none).
pub const AOV_NORMAL: u32 = 2;
/// `GpuTile::aov`: the material's diffuse colour times its texture at the first hit.
pub const AOV_ALBEDO: u32 = 3;
/// `GpuTile::aov`: the first hit's kind (1 triangle, 2 sphere, 3 plane, 0 none) and
/// index (a triangle's scene-order index), as floats (exact below 2^24).
pub const AOV_PRIMITIVE: u32 = 4;
/// `GpuTile::aov`: the mean over the lights (and their samples) of the light reaching
/// the first hit past the shadow rays, per channel: 1 lit, 0 in shadow.
pub const AOV_SHADOW: u32 = 5;

/// `GpuMaterial::texture` of an untextured material.
pub const NO_TEXTURE: u32 = u32::MAX;
/// `GpuTexture::wrap_s`/`wrap_t`: GL_REPEAT.
pub const WRAP_REPEAT: u32 = 0;
/// `GpuTexture::wrap_s`/`wrap_t`: GL_CLAMP_TO_EDGE.
pub const WRAP_CLAMP_TO_EDGE: u32 = 1;
/// `GpuTexture::wrap_s`/`wrap_t`: GL_MIRRORED_REPEAT.
pub const WRAP_MIRRORED_REPEAT: u32 = 2;

/// Marks "no material": a vertex outside any Gouraud-shaded mesh.
pub const NO_MATERIAL: u32 = u32::MAX;

/// One node of the binary BVH, 32 bytes.
///
/// An inner node has `count == 0` and its two children at `nodes[first]` and
/// `nodes[first + 1]`; a leaf holds `count` triangles starting at `triangles[first]`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuBvhNode {
    pub aabb_min: [f32; 3],
    pub first: u32,
    pub aabb_max: [f32; 3],
    pub count: u32,
}

/// One node of the GPU's compressed eight-wide BVH, 80 bytes: five texels for eight child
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
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuWideNode {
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

/// One triangle in BVH leaf order, 48 bytes: the positions the ray test reads, plus what
/// the hit needs to find its vertices and material.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuTriangle {
    pub v0: [f32; 3],
    /// Index of this triangle in scene order (into `GpuTriangleIndices`): the primitive id.
    pub scene_index: u32,
    pub v1: [f32; 3],
    pub material: u32,
    pub v2: [f32; 3],
    /// One of the `SHADING_*` constants.
    pub shading: u32,
}

/// The three vertex indices of a triangle, in scene order, 12 bytes (std430 packs a
/// struct of one `uint[3]` without padding).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuTriangleIndices {
    pub vertices: [u32; 3],
}

/// One mesh vertex in world space, 32 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuVertex {
    pub position: [f32; 3],
    pub u: f32,
    /// Unit normal.
    pub normal: [f32; 3],
    pub v: f32,
}

/// The OpenGL material with Whitted's mirror and transparency weights, 96 bytes.
/// Colours are linear RGB.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuMaterial {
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
    /// Index into the textures, or `NO_TEXTURE`.
    pub texture: u32,
    /// Weight of the mirror-reflected ray.
    pub reflectivity: [f32; 3],
    pub _pad1: u32,
    /// Weight of the refracted ray, and the tint of shadows through the material.
    pub transparency: [f32; 3],
    pub _pad2: u32,
}

/// One light, 144 bytes.
///
/// For `LIGHT_GL_DIRECTIONAL`, `position` is the unit direction *toward* the light.
/// The attenuation factors apply to `LIGHT_GL_POSITIONAL` only; the cone fields to the spots:
/// `spot_cos_cutoff` and `spot_exponent` to GL spots (`spot_cutoff_is_180` disables the cone),
/// `cone_scale`/`cone_offset` (KHR_lights_punctual's `lightAngleScale`/`lightAngleOffset`)
/// to glTF spots. `range` is the glTF range window, 0 for none.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuLight {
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

/// An analytic sphere, 32 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuSphere {
    pub center: [f32; 3],
    pub radius: f32,
    pub material: u32,
    pub _pad: [u32; 3],
}

/// An infinite plane `dot(normal, x) + d = 0` with a unit normal, 32 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuPlane {
    pub normal: [f32; 3],
    pub d: f32,
    pub material: u32,
    pub _pad: [u32; 3],
}

/// The spheres and planes of a scene with at most [`ANALYTIC_SPHERES`] spheres, and
/// likewise planes, 512 bytes, a uniform buffer beside their texel buffers.
///
/// Every ray tests every sphere and plane, in loops that the kernels unroll when the
/// count is a specialization constant (`SPEC_SPHERE_COUNT`, `SPEC_PLANE_COUNT`); at the
/// unrolled loops' constant addresses lavapipe reads a uniform buffer once for all
/// SIMD lanes, where it calls a function per texel fetch. Unused slots are zero.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuAnalytic {
    pub spheres: [GpuSphere; ANALYTIC_SPHERES],
    pub planes: [GpuPlane; ANALYTIC_PLANES],
}

/// Camera and frame parameters, the uniform buffer, 160 bytes.
///
/// The primary ray through pixel `(x, y)` at sub-pixel offset `(sx, sy)` in `[0, 1)` is
/// built from `px = 2 (x + sx) / width - 1`, `py = 1 - 2 (y + sy) / height`:
/// perspective: origin `eye`, direction `normalize(forward + px·right + py·up)`;
/// orthographic: origin `eye + px·right + py·up`, direction `forward`.
/// `right` and `up` are pre-scaled by the half extent of the image plane.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuFrame {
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
    pub _pad: u32,
    /// The BVH's root box, which the GPU tests before it reads a node.
    pub bvh_min: [f32; 3],
    pub _pad_min: u32,
    pub bvh_max: [f32; 3],
    pub _pad_max: u32,
}

/// One texture, 32 bytes: its texels are `texels[first_texel ..][.. width * height]`,
/// row-major from the top-left.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuTexture {
    pub first_texel: u32,
    pub width: u32,
    pub height: u32,
    /// One of the `WRAP_*` constants, along u.
    pub wrap_s: u32,
    /// One of the `WRAP_*` constants, along v.
    pub wrap_t: u32,
    pub _pad: [u32; 3],
}

/// A ray for the trace kernel, 32 bytes. Intersections count at `0 < t < t_max`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuRay {
    pub origin: [f32; 3],
    pub t_max: f32,
    /// Unit direction.
    pub direction: [f32; 3],
    pub _pad: u32,
}

/// What the trace kernel found for one ray, 16 bytes: `kind` is a `HIT_*` constant of
/// `cpu::traverse` for closest-hit rays, 1 (blocked) or 0 for any-hit rays; `index` is a
/// sphere's or plane's index, or a triangle's in scene order (`GpuTriangle::scene_index`);
/// `walk` says how the trace kernel walked the ray (a `WALK_*` constant; the CPU writes
/// 0), which the tests check.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuRayHit {
    pub t: f32,
    pub kind: u32,
    pub index: u32,
    pub walk: u32,
}

/// Push constants of the render kernel: the tile of the image this dispatch covers, and
/// the first pixel of the output band bound for it, 32 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuTile {
    pub origin_x: u32,
    pub origin_y: u32,
    pub width: u32,
    pub height: u32,
    /// Image pixel index of element 0 of the bound output range.
    pub output_first_pixel: u32,
    /// What the render kernel writes: `AOV_COLOR`, or one of the other `AOV_*`.
    pub aov: u32,
    /// The order of the dispatch's rows of workgroups: row `y` of `n` does the work of row
    /// `y * group_stride % n` (`gpu::render::group_stride`).
    pub group_stride: u32,
    pub _pad: u32,
}

const _: () = {
    assert!(size_of::<GpuBvhNode>() == 32);
    assert!(size_of::<GpuWideNode>() == 80);
    assert!(size_of::<GpuTriangle>() == 48);
    assert!(size_of::<GpuTriangleIndices>() == 12);
    assert!(size_of::<GpuVertex>() == 32);
    assert!(size_of::<GpuMaterial>() == 96);
    assert!(size_of::<GpuLight>() == 144);
    assert!(size_of::<GpuSphere>() == 32);
    assert!(size_of::<GpuPlane>() == 32);
    assert!(size_of::<GpuFrame>() == 160);
    assert!(size_of::<GpuAnalytic>() == 512);
    assert!(size_of::<GpuTile>() == 32);
    assert!(size_of::<GpuRay>() == 32);
    assert!(size_of::<GpuTexture>() == 32);
    assert!(size_of::<GpuRayHit>() == 16);
};

/// Every constant above as a `(NAME, value)` pair, handed to glslang as `#define`s by
/// `build.rs`, so the shaders never spell a binding or a constant by hand.
pub fn shader_defines() -> Vec<(&'static str, String)> {
    let u = |v: u32| format!("{v}u");
    vec![
        ("BINDING_FRAME", u(BINDING_FRAME)),
        ("BINDING_NODES", u(BINDING_NODES)),
        ("BINDING_TRIANGLES", u(BINDING_TRIANGLES)),
        ("BINDING_TRIANGLE_INDICES", u(BINDING_TRIANGLE_INDICES)),
        ("BINDING_VERTICES", u(BINDING_VERTICES)),
        ("BINDING_VERTEX_MATERIALS", u(BINDING_VERTEX_MATERIALS)),
        ("BINDING_MATERIALS", u(BINDING_MATERIALS)),
        ("BINDING_LIGHTS", u(BINDING_LIGHTS)),
        ("BINDING_SPHERES", u(BINDING_SPHERES)),
        ("BINDING_PLANES", u(BINDING_PLANES)),
        ("BINDING_VERTEX_COLORS", u(BINDING_VERTEX_COLORS)),
        ("BINDING_OUTPUT", u(BINDING_OUTPUT)),
        ("BINDING_RAYS", u(BINDING_RAYS)),
        ("BINDING_RAY_HITS", u(BINDING_RAY_HITS)),
        ("BINDING_TEXTURES", u(BINDING_TEXTURES)),
        ("BINDING_TEXELS", u(BINDING_TEXELS)),
        ("BINDING_ANALYTIC", u(BINDING_ANALYTIC)),
        ("NO_TEXTURE", u(NO_TEXTURE)),
        ("WRAP_REPEAT", u(WRAP_REPEAT)),
        ("WRAP_CLAMP_TO_EDGE", u(WRAP_CLAMP_TO_EDGE)),
        ("WRAP_MIRRORED_REPEAT", u(WRAP_MIRRORED_REPEAT)),
        ("TRACE_WORKGROUP_SIZE", u(TRACE_WORKGROUP_SIZE)),
        ("TRACE_PACKET", u(TRACE_PACKET)),
        ("TRACE_REFILLED", u(TRACE_REFILLED)),
        ("WALK_ALONE", u(WALK_ALONE)),
        ("WALK_PACKET", u(WALK_PACKET)),
        ("WALK_REFILLED", u(WALK_REFILLED)),
        ("TRACE_CLOSEST", u(TRACE_CLOSEST)),
        ("TRACE_ANY", u(TRACE_ANY)),
        ("RENDER_WORKGROUP_WIDTH", u(RENDER_WORKGROUP_WIDTH)),
        ("RENDER_WORKGROUP_HEIGHT", u(RENDER_WORKGROUP_HEIGHT)),
        ("VERTEX_WORKGROUP_SIZE", u(VERTEX_WORKGROUP_SIZE)),
        ("SPEC_STACK_SIZE", u(SPEC_STACK_SIZE)),
        ("SPEC_FEATURE_WHITTED", u(SPEC_FEATURE_WHITTED)),
        ("SPEC_FEATURE_AREA_LIGHTS", u(SPEC_FEATURE_AREA_LIGHTS)),
        ("SPEC_FEATURE_TEXTURES", u(SPEC_FEATURE_TEXTURES)),
        (
            "SPEC_FEATURE_TRANSPARENT_SHADOWS",
            u(SPEC_FEATURE_TRANSPARENT_SHADOWS),
        ),
        ("SPEC_FEATURE_AOV", u(SPEC_FEATURE_AOV)),
        ("SPEC_FEATURE_GOURAUD", u(SPEC_FEATURE_GOURAUD)),
        ("SPEC_FEATURE_ANALYTIC", u(SPEC_FEATURE_ANALYTIC)),
        ("SPEC_SPHERE_COUNT", u(SPEC_SPHERE_COUNT)),
        ("SPEC_PLANE_COUNT", u(SPEC_PLANE_COUNT)),
        ("SPEC_RAY_STACK_SIZE", u(SPEC_RAY_STACK_SIZE)),
        ("COUNT_FROM_FRAME", u(COUNT_FROM_FRAME)),
        ("ANALYTIC_SPHERES", u(ANALYTIC_SPHERES as u32)),
        ("ANALYTIC_PLANES", u(ANALYTIC_PLANES as u32)),
        ("PROJECTION_PERSPECTIVE", u(PROJECTION_PERSPECTIVE)),
        ("PROJECTION_ORTHOGRAPHIC", u(PROJECTION_ORTHOGRAPHIC)),
        ("SHADING_FLAT", u(SHADING_FLAT)),
        ("SHADING_GOURAUD", u(SHADING_GOURAUD)),
        ("SHADING_PHONG", u(SHADING_PHONG)),
        ("SPECULAR_PHONG", u(SPECULAR_PHONG)),
        ("SPECULAR_BLINN", u(SPECULAR_BLINN)),
        ("LIGHT_GL_DIRECTIONAL", u(LIGHT_GL_DIRECTIONAL)),
        ("LIGHT_GL_POSITIONAL", u(LIGHT_GL_POSITIONAL)),
        ("LIGHT_GLTF_POINT", u(LIGHT_GLTF_POINT)),
        ("LIGHT_GLTF_SPOT", u(LIGHT_GLTF_SPOT)),
        ("LIGHT_AREA_RECT", u(LIGHT_AREA_RECT)),
        ("LIGHT_AREA_SPHERE", u(LIGHT_AREA_SPHERE)),
        ("NO_MATERIAL", u(NO_MATERIAL)),
        ("MAX_RAY_DEPTH", u(MAX_RAY_DEPTH)),
        ("MAX_SHADOW_LAYERS", u(MAX_SHADOW_LAYERS)),
        ("SEED_FROM_PIXEL", u(SEED_FROM_PIXEL)),
        ("AOV_COLOR", u(AOV_COLOR)),
        ("AOV_DEPTH", u(AOV_DEPTH)),
        ("AOV_NORMAL", u(AOV_NORMAL)),
        ("AOV_ALBEDO", u(AOV_ALBEDO)),
        ("AOV_PRIMITIVE", u(AOV_PRIMITIVE)),
        ("AOV_SHADOW", u(AOV_SHADOW)),
    ]
}
