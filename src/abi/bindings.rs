//! The one descriptor set every kernel binds: what each binding holds and how the kernels
//! read it. The pipelines' descriptor-set layout (`gpu::bindings`) and the GLSL header's
//! declarations both come from [`BINDINGS`].

use super::{
    Glsl, GlslType, GpuAnalytic, GpuFrame, GpuLight, GpuMaterial, GpuMaterialMaps, GpuPlane,
    GpuRay, GpuRayHit, GpuSphere, GpuStruct, GpuTexture, GpuTextureSlot, GpuTriangle,
    GpuTriangleIndices, GpuVertex, GpuVertexAttributes, GpuWideNode, StructLayout,
};

gpu_enum! {
    /// A binding of the descriptor set: its code is its binding number.
    pub enum Binding ("BINDING") {
        /// The frame's uniform block ([`GpuFrame`]).
        Frame = 0,
        /// The wide tree ([`GpuWideNode`]).
        Nodes = 1,
        /// The triangles ([`GpuTriangle`]), in the wide tree's leaf order.
        Triangles = 2,
        /// The triangles' vertex indices ([`GpuTriangleIndices`]), in scene order.
        TriangleIndices = 3,
        /// The mesh vertices ([`GpuVertex`]).
        Vertices = 4,
        /// Per vertex, the material of its Gouraud-shaded mesh or `NO_MATERIAL`.
        VertexMaterials = 5,
        Materials = 6,
        Lights = 7,
        Spheres = 8,
        Planes = 9,
        /// The Gouraud pass's front and back colour of every vertex.
        VertexColors = 10,
        /// The rendered image (or output beside it), one linear RGBA `vec4` a pixel.
        Output = 11,
        /// The trace kernel's rays ([`GpuRay`]).
        Rays = 12,
        /// The trace kernel's hits ([`GpuRayHit`]), where the layout kernel writes too.
        RayHits = 13,
        Textures = 14,
        /// Every texture's texels, one 32-bit word each in its texture's encoding (lavapipe
        /// has no descriptor indexing, so all textures share one buffer and are decoded and
        /// filtered by hand).
        Texels = 15,
        /// The spheres and planes of a scene with few of them ([`GpuAnalytic`]).
        Analytic = 16,
        /// What varies the materials that have maps ([`GpuMaterialMaps`]).
        MaterialMaps = 17,
        /// The materials' textures as they read them ([`GpuTextureSlot`]).
        TextureSlots = 18,
        /// Tangents, vertex colours and the second texture coordinates
        /// ([`GpuVertexAttributes`]).
        VertexAttributes = 19,
    }
}

/// Number of bindings in the descriptor set.
pub const BINDING_COUNT: usize = Binding::ALL.len();

/// The 32-bit words a texel of a texel-buffer view holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TexelFormat {
    /// One word (`R32_UINT`): arrays whose elements are not a multiple of 16 bytes.
    Word,
    /// Four words (`R32G32B32A32_UINT`).
    Quad,
}

impl TexelFormat {
    /// Bytes of one texel.
    pub const fn bytes(self) -> u64 {
        match self {
            TexelFormat::Word => 4,
            TexelFormat::Quad => 16,
        }
    }
}

/// How the kernels read or write a binding.
#[derive(Clone, Copy, Debug)]
pub enum BindingKind {
    /// A uniform buffer holding one struct, the GLSL block `block` named `instance`.
    Uniform {
        block: &'static str,
        instance: &'static str,
        layout: StructLayout,
    },
    /// One of the scene's read-only arrays, read through a texel buffer of 32-bit words
    /// (`view` in GLSL) by the generated `loader(i)`, which decodes element `i`; the
    /// kernels read it by `reader(i)`, the loader itself or a function of
    /// `shaders/common.glsl` that calls it. lavapipe gathers a texel buffer's words in
    /// straight-line SIMD code, where it reads a storage buffer lane by lane with a branch
    /// per word.
    Texels {
        format: TexelFormat,
        element: Glsl,
        view: &'static str,
        loader: &'static str,
        reader: &'static str,
    },
    /// A storage buffer holding the array `array` of `element`, the GLSL block `block`.
    /// `dynamic` ones (the outputs and the rays, which may exceed
    /// `maxStorageBufferRange`) are bound a window at a time, at dynamic offsets given in
    /// binding order.
    Storage {
        block: &'static str,
        array: &'static str,
        element: Glsl,
        access: Access,
        dynamic: bool,
    },
}

/// What the kernels do with a storage buffer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Access {
    ReadOnly,
    WriteOnly,
    ReadWrite,
}

/// One binding of the descriptor set.
#[derive(Clone, Copy, Debug)]
pub struct BindingAbi {
    pub binding: Binding,
    /// What it holds, for messages ("its triangles buffer needs ...").
    pub name: &'static str,
    pub kind: BindingKind,
}

const fn texels(
    binding: Binding,
    name: &'static str,
    format: TexelFormat,
    element: Glsl,
    (view, loader): (&'static str, &'static str),
) -> BindingAbi {
    BindingAbi {
        binding,
        name,
        kind: BindingKind::Texels {
            format,
            element,
            view,
            loader,
            reader: loader,
        },
    }
}

impl BindingAbi {
    /// A texel binding the kernels read by `reader` rather than by its loader.
    const fn read_by(mut self, function: &'static str) -> BindingAbi {
        if let BindingKind::Texels { ref mut reader, .. } = self.kind {
            *reader = function;
        }
        self
    }
}

const fn storage(
    binding: Binding,
    name: &'static str,
    (block, array): (&'static str, &'static str),
    element: Glsl,
    access: Access,
    dynamic: bool,
) -> BindingAbi {
    BindingAbi {
        binding,
        name,
        kind: BindingKind::Storage {
            block,
            array,
            element,
            access,
            dynamic,
        },
    }
}

const fn uniform(
    binding: Binding,
    name: &'static str,
    (block, instance): (&'static str, &'static str),
    layout: StructLayout,
) -> BindingAbi {
    BindingAbi {
        binding,
        name,
        kind: BindingKind::Uniform {
            block,
            instance,
            layout,
        },
    }
}

use Access::{ReadOnly, ReadWrite, WriteOnly};
use TexelFormat::{Quad, Word};

/// Every binding, in binding order.
pub const BINDINGS: [BindingAbi; BINDING_COUNT] = [
    uniform(
        Binding::Frame,
        "frame",
        ("FrameBlock", "frame"),
        GpuFrame::LAYOUT,
    ),
    texels(
        Binding::Nodes,
        "BVH nodes",
        Quad,
        GpuWideNode::GLSL,
        ("node_words", "load_node"),
    ),
    texels(
        Binding::Triangles,
        "triangles",
        Quad,
        GpuTriangle::GLSL,
        ("triangle_words", "load_triangle"),
    ),
    texels(
        Binding::TriangleIndices,
        "triangle indices",
        Word,
        GpuTriangleIndices::GLSL,
        ("triangle_index_words", "load_triangle_indices"),
    ),
    texels(
        Binding::Vertices,
        "vertices",
        Quad,
        GpuVertex::GLSL,
        ("vertex_words", "load_vertex"),
    ),
    texels(
        Binding::VertexMaterials,
        "vertex materials",
        Word,
        Glsl::Uint,
        ("vertex_material_words", "load_vertex_material"),
    ),
    texels(
        Binding::Materials,
        "materials",
        Quad,
        GpuMaterial::GLSL,
        ("material_words", "load_material"),
    ),
    texels(
        Binding::Lights,
        "lights",
        Quad,
        GpuLight::GLSL,
        ("light_words", "load_light"),
    ),
    // The spheres and planes are read through `load_sphere` and `load_plane`
    // (shaders/common.glsl), which take them from the analytic block where it holds them.
    texels(
        Binding::Spheres,
        "spheres",
        Quad,
        GpuSphere::GLSL,
        ("sphere_words", "load_sphere_texels"),
    )
    .read_by("load_sphere"),
    texels(
        Binding::Planes,
        "planes",
        Quad,
        GpuPlane::GLSL,
        ("plane_words", "load_plane_texels"),
    )
    .read_by("load_plane"),
    storage(
        Binding::VertexColors,
        "vertex colours",
        ("VertexColorBuffer", "vertex_colors"),
        Glsl::Vec4,
        ReadWrite,
        false,
    ),
    storage(
        Binding::Output,
        "output",
        ("OutputBuffer", "pixels"),
        Glsl::Vec4,
        WriteOnly,
        true,
    ),
    storage(
        Binding::Rays,
        "rays",
        ("RayBuffer", "rays"),
        GpuRay::GLSL,
        ReadOnly,
        true,
    ),
    storage(
        Binding::RayHits,
        "ray hits",
        ("RayHitBuffer", "ray_hits"),
        GpuRayHit::GLSL,
        WriteOnly,
        true,
    ),
    texels(
        Binding::Textures,
        "textures",
        Quad,
        GpuTexture::GLSL,
        ("texture_words", "load_texture"),
    ),
    texels(
        Binding::Texels,
        "texels",
        Word,
        Glsl::Uint,
        ("texel_words", "load_texel"),
    ),
    uniform(
        Binding::Analytic,
        "spheres and planes (uniform)",
        ("AnalyticBlock", "analytic"),
        GpuAnalytic::LAYOUT,
    ),
    texels(
        Binding::MaterialMaps,
        "material maps",
        Quad,
        GpuMaterialMaps::GLSL,
        ("material_map_words", "load_material_maps"),
    ),
    texels(
        Binding::TextureSlots,
        "texture slots",
        Quad,
        GpuTextureSlot::GLSL,
        ("texture_slot_words", "load_texture_slot"),
    ),
    texels(
        Binding::VertexAttributes,
        "vertex attributes",
        Quad,
        GpuVertexAttributes::GLSL,
        ("vertex_attribute_words", "load_vertex_attributes"),
    ),
];

const _: () = {
    let mut i = 0;
    while i < BINDING_COUNT {
        assert!(
            BINDINGS[i].binding as usize == i,
            "BINDINGS is in binding order"
        );
        i += 1;
    }
};

impl Binding {
    /// What the binding holds and how it is read.
    pub const fn abi(self) -> BindingAbi {
        BINDINGS[self as usize]
    }

    /// Whether the binding is bound at a dynamic offset.
    pub const fn is_dynamic(self) -> bool {
        matches!(self.abi().kind, BindingKind::Storage { dynamic: true, .. })
    }

    /// The texel format of a binding read through a texel buffer; `None` for the others.
    pub const fn texel_format(self) -> Option<TexelFormat> {
        match self.abi().kind {
            BindingKind::Texels { format, .. } => Some(format),
            _ => None,
        }
    }
}
