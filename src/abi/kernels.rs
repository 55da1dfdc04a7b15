//! The compute kernels: their workgroup sizes, push constants and specialization
//! constants, and the outputs the render kernel writes.

use super::{GpuStruct, SpecBool, StructLayout};

gpu_constants! {
    KERNEL_CONSTANTS;

    /// Workgroup width of the render kernel: lavapipe's subgroup size of 8. render.comp
    /// maps each SIMD batch of eight invocations to a 4 × 2 block of pixels, for an 8 × 8
    /// workgroup only.
    pub const RENDER_WORKGROUP_WIDTH: u32 = 8;
    /// Workgroup height of the render kernel.
    pub const RENDER_WORKGROUP_HEIGHT: u32 = 8;
    /// Workgroup size of the per-vertex Gouraud pass.
    pub const VERTEX_WORKGROUP_SIZE: u32 = 64;
    /// Workgroup size of the trace kernel (and of the layout kernel, dispatched as it is).
    pub const TRACE_WORKGROUP_SIZE: u32 = 64;
}

const _: () = assert!(
    RENDER_WORKGROUP_WIDTH == 8 && RENDER_WORKGROUP_HEIGHT == 8,
    "render.comp maps 4 x 2 pixel blocks within an 8 x 8 workgroup"
);

gpu_enum! {
    /// What the render kernel writes for each pixel (`GpuRenderPush::aov`): the image, or
    /// an output beside it from the pixel-centre camera ray's first hit.
    pub enum Aov ("AOV") {
        /// The rendered colour.
        Color = 0,
        /// Distance along the camera ray to the first hit (0 for none), in every channel.
        Depth = 1,
        /// The shading normal at the first hit, facing the camera (0 for none).
        Normal = 2,
        /// The material's diffuse colour times its texture at the first hit.
        Albedo = 3,
        /// The first hit's kind (1 triangle, 2 sphere, 3 plane, 0 none) and index (a
        /// triangle's scene-order index), as floats (exact below 2^24).
        Primitive = 4,
        /// The mean over the lights (and their samples) of the light reaching the first
        /// hit past the shadow rays, per channel: 1 lit, 0 in shadow.
        Shadow = 5,
    }
}

gpu_struct! {
    /// Push constants of the render kernel: the tile of the image one dispatch covers.
    #[derive(Default)]
    pub struct GpuRenderPush (32 bytes) {
        pub origin_x: u32,
        pub origin_y: u32,
        pub width: u32,
        pub height: u32,
        /// Image pixel index of element 0 of the bound output range.
        pub output_first_pixel: u32,
        /// What the kernel writes: an [`Aov`] code.
        pub aov: u32,
        /// The order of the dispatch's rows of workgroups: row `y` of `n` does the work of
        /// row `y * group_stride % n` (`gpu::commands::group_stride`).
        pub group_stride: u32,
        pub _pad: u32,
    }
}

gpu_struct! {
    /// Push constants of the Gouraud pass: the vertices one dispatch covers.
    #[derive(Default)]
    pub struct GpuVertexPush (16 bytes) {
        pub first_vertex: u32,
        pub vertex_count: u32,
        pub _pad: [u32; 2],
    }
}

gpu_struct! {
    /// Push constants of the trace kernel: the rays of the bound chunk one dispatch covers
    /// and how it walks them.
    #[derive(Default)]
    pub struct GpuTracePush (32 bytes) {
        /// The dispatch's first ray within the bound chunk.
        pub first_ray: u32,
        pub ray_count: u32,
        /// A [`TraceScheme`](super::TraceScheme) code.
        pub scheme: u32,
        /// A [`Query`](super::Query) code.
        pub query: u32,
        /// As [`GpuRenderPush::group_stride`].
        pub group_stride: u32,
        pub _pad: [u32; 3],
    }
}

gpu_struct! {
    /// Push constants of the layout kernel, which copies one of the scene's arrays
    /// through its decoder for the tests.
    #[derive(Default)]
    pub struct GpuLayoutPush (16 bytes) {
        pub first: u32,
        pub count: u32,
        /// The array's [`Binding`](super::Binding) code.
        pub binding: u32,
        /// As [`GpuRenderPush::group_stride`].
        pub group_stride: u32,
    }
}

gpu_struct! {
    /// What the pipelines are specialised for: each field a specialization constant, its
    /// `constant_id` the field's place, its GLSL name the field's in capitals. The driver's
    /// compiler drops the code of the features a scene does not use, which keeps the SIMD
    /// kernel of a simple scene small; lavapipe runs every branch of the code it keeps,
    /// taken or not.
    pub struct GpuSpecialization (44 bytes) {
        /// Traversal stack entries: the wide tree's depth.
        pub stack_size: u32,
        /// Whether any reflected or refracted ray can be traced.
        pub feature_whitted: SpecBool,
        /// Whether the scene has area lights.
        pub feature_area_lights: SpecBool,
        /// Whether any material is textured.
        pub feature_textures: SpecBool,
        /// Whether shadow rays pass through transparent surfaces.
        pub feature_transparent_shadows: SpecBool,
        /// Whether the render kernel writes an output beside the image rather than the
        /// image: each alone is what lavapipe compiles at the first frame.
        pub feature_aov: SpecBool,
        /// Whether any mesh is shaded Gouraud (the vertex colours).
        pub feature_gouraud: SpecBool,
        /// Whether the scene has spheres or planes.
        pub feature_analytic: SpecBool,
        /// The scene's sphere count where [`GpuAnalytic`](super::GpuAnalytic) holds its
        /// spheres, else [`COUNT_FROM_FRAME`](super::COUNT_FROM_FRAME).
        pub sphere_count: u32,
        /// Likewise for the planes.
        pub plane_count: u32,
        /// Entries of the render kernel's ray stack, the scene's `max_depth` plus one:
        /// lavapipe zeroes a kernel's local arrays at every batch of invocations.
        pub ray_stack_size: u32,
    }
}

impl GpuSpecialization {
    /// The values the GLSL header declares, which only size the arrays glslang compiles:
    /// every pipeline is specialised.
    pub const GLSL_DEFAULTS: GpuSpecialization = GpuSpecialization {
        stack_size: 64,
        feature_whitted: SpecBool(1),
        feature_area_lights: SpecBool(1),
        feature_textures: SpecBool(1),
        feature_transparent_shadows: SpecBool(1),
        feature_aov: SpecBool(0),
        feature_gouraud: SpecBool(1),
        feature_analytic: SpecBool(1),
        sphere_count: super::COUNT_FROM_FRAME,
        plane_count: super::COUNT_FROM_FRAME,
        ray_stack_size: super::MAX_RAY_DEPTH + 1,
    };
}

/// The compute kernels, one SPIR-V module each.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Kernel {
    /// Shades every pixel of a tile: the image or an output beside it.
    Render,
    /// The Gouraud pass over the vertices.
    Vertex,
    /// Ray queries over a list of rays, for the benchmarks and the library's tracing.
    Trace,
    /// Copies a scene array through its decoder, for the tests.
    Layout,
}

/// What build.rs and the pipelines need of a kernel.
#[derive(Clone, Copy, Debug)]
pub struct KernelAbi {
    pub kernel: Kernel,
    /// The GLSL source under `shaders/`; its SPIR-V is `<stem>.spv` in `OUT_DIR`.
    pub source: &'static str,
    /// Defined while the kernel compiles: it selects the kernel's push constants in the
    /// GLSL header.
    pub define: &'static str,
    /// The kernel's push constants, the block `push` in GLSL.
    pub push: StructLayout,
}

/// Every kernel, in [`Kernel`] order.
pub const KERNELS: [KernelAbi; 4] = [
    KernelAbi {
        kernel: Kernel::Render,
        source: "render.comp",
        define: "KERNEL_RENDER",
        push: GpuRenderPush::LAYOUT,
    },
    KernelAbi {
        kernel: Kernel::Vertex,
        source: "vertex.comp",
        define: "KERNEL_VERTEX",
        push: GpuVertexPush::LAYOUT,
    },
    KernelAbi {
        kernel: Kernel::Trace,
        source: "trace.comp",
        define: "KERNEL_TRACE",
        push: GpuTracePush::LAYOUT,
    },
    KernelAbi {
        kernel: Kernel::Layout,
        source: "layout.comp",
        define: "KERNEL_LAYOUT",
        push: GpuLayoutPush::LAYOUT,
    },
];

const _: () = {
    let mut i = 0;
    while i < KERNELS.len() {
        assert!(
            KERNELS[i].kernel as usize == i,
            "KERNELS is in Kernel order"
        );
        i += 1;
    }
};

impl Kernel {
    pub const fn abi(self) -> KernelAbi {
        KERNELS[self as usize]
    }
}

/// Bytes of the one push-constant range every pipeline layout declares: the largest
/// kernel's.
pub const PUSH_CONSTANT_BYTES: usize = {
    let mut most = 0;
    let mut i = 0;
    while i < KERNELS.len() {
        if KERNELS[i].push.size > most {
            most = KERNELS[i].push.size;
        }
        i += 1;
    }
    most
};
