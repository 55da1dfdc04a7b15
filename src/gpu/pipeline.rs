//! The descriptor set layout, pipeline layout and the compute pipelines (the Gouraud
//! vertex pass, the render kernel for the image and for the outputs beside it, and the
//! trace kernel), specialised with the traversal stack size and the scene's features.

use ash::vk;

use super::context::Context;
use super::vk_error;
use crate::error::Error;
use crate::layout::*;
use crate::prepared::PreparedScene;

/// The render kernel's SPIR-V (unoptimised, names kept), reading the scene's arrays
/// through storage texel buffers ([`TexelBuffers::Storage`]).
pub const RENDER_SPV: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/render.spv"));
const VERTEX_SPV: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/vertex.spv"));
/// The trace kernel's SPIR-V (the benchmark workloads); tests/layout.rs reflects on its
/// ray structs.
pub const TRACE_SPV: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/trace.spv"));
/// The layout kernel's SPIR-V, which declares every scene struct in a storage buffer:
/// tests/layout.rs reflects on it.
pub const LAYOUT_SPV: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/layout.spv"));

/// The same kernels reading the scene's arrays through uniform texel buffers
/// ([`TexelBuffers::Uniform`]).
const RENDER_UNIFORM_TEXELS_SPV: &[u8] =
    include_bytes!(concat!(env!("OUT_DIR"), "/render-uniform-texels.spv"));
const VERTEX_UNIFORM_TEXELS_SPV: &[u8] =
    include_bytes!(concat!(env!("OUT_DIR"), "/vertex-uniform-texels.spv"));
const TRACE_UNIFORM_TEXELS_SPV: &[u8] =
    include_bytes!(concat!(env!("OUT_DIR"), "/trace-uniform-texels.spv"));
const LAYOUT_UNIFORM_TEXELS_SPV: &[u8] =
    include_bytes!(concat!(env!("OUT_DIR"), "/layout-uniform-texels.spv"));

/// How the kernels read the scene's arrays (the bindings of [`texel_format`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TexelBuffers {
    /// Storage texel buffers, read by `imageLoad`: on lavapipe 25 every GPU workload
    /// runs 1.02 to 1.18 times faster than through uniform ones (the README gives the
    /// figures). The eleven views count against `maxPerStageDescriptorStorageImages`,
    /// of which Vulkan guarantees only four.
    Storage,
    /// Uniform texel buffers, read by `texelFetch`: for devices with fewer storage
    /// image descriptors. They count against `maxPerStageDescriptorSampledImages`, which
    /// Vulkan guarantees to be at least 16.
    Uniform,
}

impl TexelBuffers {
    /// The kind's name in `specula devices`.
    pub fn name(self) -> &'static str {
        match self {
            TexelBuffers::Storage => "storage",
            TexelBuffers::Uniform => "uniform",
        }
    }

    /// The descriptor type of the texel bindings.
    pub fn descriptor_type(self) -> vk::DescriptorType {
        match self {
            TexelBuffers::Storage => vk::DescriptorType::STORAGE_TEXEL_BUFFER,
            TexelBuffers::Uniform => vk::DescriptorType::UNIFORM_TEXEL_BUFFER,
        }
    }

    /// The usage of a buffer bound to a texel binding (and uploaded by a copy).
    pub fn buffer_usage(self) -> vk::BufferUsageFlags {
        let read = match self {
            TexelBuffers::Storage => vk::BufferUsageFlags::STORAGE_TEXEL_BUFFER,
            TexelBuffers::Uniform => vk::BufferUsageFlags::UNIFORM_TEXEL_BUFFER,
        };
        read | vk::BufferUsageFlags::TRANSFER_DST
    }
}

/// The number of bindings read through texel buffers.
pub fn texel_binding_count() -> u32 {
    (0..BINDING_COUNT)
        .filter(|&b| texel_format(b).is_some())
        .count() as u32
}

/// Whether a binding is bound at a dynamic offset: the outputs and the ray input, which
/// may exceed `maxStorageBufferRange` and are bound a window at a time. Their dynamic
/// offsets go in binding order: output, rays, ray hits.
pub fn is_dynamic(binding: u32) -> bool {
    matches!(binding, BINDING_OUTPUT | BINDING_RAYS | BINDING_RAY_HITS)
}

/// The format of the texel-buffer view the kernels read a binding through: the scene's
/// read-only arrays, as 32-bit words, four to a texel where the struct is a multiple of 16
/// bytes. lavapipe gathers a texel buffer's words in straight-line SIMD code, where it
/// reads a storage buffer lane by lane with a branch per word (the README gives the
/// gain). `None` for the other bindings. The eleven views count against
/// `maxPerStageDescriptorSampledImages`, which Vulkan guarantees to be at least 16.
pub fn texel_format(binding: u32) -> Option<vk::Format> {
    match binding {
        BINDING_TRIANGLE_INDICES | BINDING_VERTEX_MATERIALS => Some(vk::Format::R32_UINT),
        BINDING_NODES | BINDING_TRIANGLES | BINDING_VERTICES | BINDING_MATERIALS
        | BINDING_LIGHTS | BINDING_SPHERES | BINDING_PLANES | BINDING_TEXTURES | BINDING_TEXELS => {
            Some(vk::Format::R32G32B32A32_UINT)
        }
        _ => None,
    }
}

/// Bytes of one texel of `format` (one of [`texel_format`]'s).
pub fn texel_bytes(format: vk::Format) -> u64 {
    if format == vk::Format::R32_UINT {
        4
    } else {
        16
    }
}

/// The descriptor type of each binding, with the texel bindings as `texels`.
pub fn descriptor_type(binding: u32, texels: TexelBuffers) -> vk::DescriptorType {
    match binding {
        BINDING_FRAME | BINDING_ANALYTIC => vk::DescriptorType::UNIFORM_BUFFER,
        b if texel_format(b).is_some() => texels.descriptor_type(),
        b if is_dynamic(b) => vk::DescriptorType::STORAGE_BUFFER_DYNAMIC,
        _ => vk::DescriptorType::STORAGE_BUFFER,
    }
}

/// What the pipelines are specialised for: the traversal stack size and the features
/// the scene uses (the `SPEC_FEATURE_*` constants).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Specialization {
    pub stack_size: u32,
    pub whitted: bool,
    pub area_lights: bool,
    pub textures: bool,
    pub transparent_shadows: bool,
    pub gouraud: bool,
    pub analytic: bool,
    /// `SPEC_SPHERE_COUNT`: the sphere count where [`GpuAnalytic`] holds the spheres.
    pub sphere_count: u32,
    /// `SPEC_PLANE_COUNT`: likewise for the planes.
    pub plane_count: u32,
    /// `SPEC_RAY_STACK_SIZE`: the scene's `max_depth` plus one.
    pub ray_stack_size: u32,
}

/// `count` as `SPEC_SPHERE_COUNT` or `SPEC_PLANE_COUNT` gives it, for a kind of which
/// [`GpuAnalytic`] holds `capacity`: the count where they fit, else [`COUNT_FROM_FRAME`].
pub fn uniform_count(count: usize, capacity: usize) -> u32 {
    if count <= capacity {
        count as u32
    } else {
        COUNT_FROM_FRAME
    }
}

impl Specialization {
    /// What `scene` needs.
    pub fn for_scene(scene: &PreparedScene) -> Specialization {
        let whitted = scene.frame.max_depth > 0
            && scene.materials.iter().any(|m| {
                m.reflectivity
                    .iter()
                    .chain(&m.transparency)
                    .any(|&w| w > 0.0)
            });
        Specialization {
            stack_size: scene.wide_depth.max(1),
            whitted,
            area_lights: scene
                .lights
                .iter()
                .any(|l| l.kind == LIGHT_AREA_RECT || l.kind == LIGHT_AREA_SPHERE),
            textures: scene.materials.iter().any(|m| m.texture != NO_TEXTURE),
            transparent_shadows: scene.frame.transparent_shadows != 0,
            gouraud: scene.has_gouraud(),
            analytic: !scene.spheres.is_empty() || !scene.planes.is_empty(),
            sphere_count: uniform_count(scene.spheres.len(), ANALYTIC_SPHERES),
            plane_count: uniform_count(scene.planes.len(), ANALYTIC_PLANES),
            ray_stack_size: scene.frame.max_depth + 1,
        }
    }

    /// Each constant's `SPEC_*` id and value; `aov` selects the render kernel's outputs
    /// beside the image.
    fn constants(&self, aov: bool) -> [(u32, u32); 11] {
        [
            (SPEC_STACK_SIZE, self.stack_size),
            (SPEC_FEATURE_WHITTED, self.whitted as u32),
            (SPEC_FEATURE_AREA_LIGHTS, self.area_lights as u32),
            (SPEC_FEATURE_TEXTURES, self.textures as u32),
            (
                SPEC_FEATURE_TRANSPARENT_SHADOWS,
                self.transparent_shadows as u32,
            ),
            (SPEC_FEATURE_AOV, aov as u32),
            (SPEC_FEATURE_GOURAUD, self.gouraud as u32),
            (SPEC_FEATURE_ANALYTIC, self.analytic as u32),
            (SPEC_SPHERE_COUNT, self.sphere_count),
            (SPEC_PLANE_COUNT, self.plane_count),
            (SPEC_RAY_STACK_SIZE, self.ray_stack_size),
        ]
    }
}

/// The compute kernels, a pipeline each.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kernel {
    /// The render kernel for the image.
    Render,
    /// The render kernel for the outputs beside the image (`AOV_*` but `AOV_COLOR`).
    RenderAov,
    /// The Gouraud vertex pass.
    Vertex,
    /// The trace kernel of the benchmark workloads.
    Trace,
    /// The layout kernel: a scene array copied through the kernels' load functions, for
    /// the tests ([`super::Renderer::copy_through_loaders`]).
    Layout,
}

impl Kernel {
    /// Number of kernels: one past the last variant.
    const COUNT: usize = Kernel::Layout as usize + 1;
}

/// Layouts for one [`Specialization`], and the pipelines of the kernels made so far.
/// Each pipeline is made when a run first needs it ([`Context::create_kernel`]): lavapipe
/// takes about a tenth of a second to create one, even from its cache.
pub struct Pipelines {
    pub set_layout: vk::DescriptorSetLayout,
    pub layout: vk::PipelineLayout,
    /// Indexed by `Kernel as usize`.
    kernels: [Option<vk::Pipeline>; Kernel::COUNT],
    pub specialization: Specialization,
}

impl Pipelines {
    fn slot(&mut self, kernel: Kernel) -> &mut Option<vk::Pipeline> {
        &mut self.kernels[kernel as usize]
    }

    /// The kernel's pipeline; an error when it was not made for this run.
    pub fn kernel(&self, kernel: Kernel) -> Result<vk::Pipeline, Error> {
        self.kernels[kernel as usize]
            .ok_or_else(|| Error::Gpu(format!("the {kernel:?} pipeline was not made")))
    }
}

impl Context {
    pub fn create_pipelines(&self, specialization: Specialization) -> Result<Pipelines, Error> {
        let bindings: Vec<_> = (0..BINDING_COUNT)
            .map(|b| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(b)
                    .descriptor_type(descriptor_type(b, self.texel_buffers))
                    .descriptor_count(1)
                    .stage_flags(vk::ShaderStageFlags::COMPUTE)
            })
            .collect();
        let set_info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&bindings);
        // SAFETY: valid create infos on a live device; each object is destroyed in
        // `destroy_pipelines`, or here when the next step fails.
        let set_layout = unsafe { self.device.create_descriptor_set_layout(&set_info, None) }
            .map_err(vk_error("creating the descriptor set layout"))?;
        let push_range = vk::PushConstantRange {
            stage_flags: vk::ShaderStageFlags::COMPUTE,
            offset: 0,
            size: size_of::<GpuTile>() as u32,
        };
        let layouts = [set_layout];
        let layout_info = vk::PipelineLayoutCreateInfo::default()
            .set_layouts(&layouts)
            .push_constant_ranges(std::slice::from_ref(&push_range));
        // SAFETY: as above.
        let layout = match unsafe { self.device.create_pipeline_layout(&layout_info, None) } {
            Ok(l) => l,
            Err(e) => {
                // SAFETY: unused.
                unsafe { self.device.destroy_descriptor_set_layout(set_layout, None) };
                return Err(vk_error("creating the pipeline layout")(e));
            }
        };
        Ok(Pipelines {
            set_layout,
            layout,
            kernels: [None; Kernel::COUNT],
            specialization,
        })
    }

    /// Makes the pipeline of `kernel` in `pipelines` unless it exists.
    pub fn create_kernel(&self, pipelines: &mut Pipelines, kernel: Kernel) -> Result<(), Error> {
        if pipelines.slot(kernel).is_none() {
            let storage = self.texel_buffers == TexelBuffers::Storage;
            let pick = |storage_spv, uniform_spv| if storage { storage_spv } else { uniform_spv };
            let (spv, aov) = match kernel {
                Kernel::Render => (pick(RENDER_SPV, RENDER_UNIFORM_TEXELS_SPV), false),
                Kernel::RenderAov => (pick(RENDER_SPV, RENDER_UNIFORM_TEXELS_SPV), true),
                Kernel::Vertex => (pick(VERTEX_SPV, VERTEX_UNIFORM_TEXELS_SPV), false),
                Kernel::Trace => (pick(TRACE_SPV, TRACE_UNIFORM_TEXELS_SPV), false),
                Kernel::Layout => (pick(LAYOUT_SPV, LAYOUT_UNIFORM_TEXELS_SPV), false),
            };
            let pipeline =
                self.create_compute_pipeline(pipelines.layout, spv, pipelines.specialization, aov)?;
            *pipelines.slot(kernel) = Some(pipeline);
        }
        Ok(())
    }

    fn create_compute_pipeline(
        &self,
        layout: vk::PipelineLayout,
        spv: &[u8],
        specialization: Specialization,
        aov: bool,
    ) -> Result<vk::Pipeline, Error> {
        let words = ash::util::read_spv(&mut std::io::Cursor::new(spv))
            .map_err(|e| Error::Gpu(format!("embedded SPIR-V is invalid: {e}")))?;
        let module_info = vk::ShaderModuleCreateInfo::default().code(&words);
        // SAFETY: the SPIR-V was produced by glslang at build time.
        let module = unsafe { self.device.create_shader_module(&module_info, None) }
            .map_err(vk_error("creating a shader module"))?;
        let constants = specialization.constants(aov);
        let entries: Vec<vk::SpecializationMapEntry> = constants
            .iter()
            .enumerate()
            .map(|(i, &(constant_id, _))| vk::SpecializationMapEntry {
                constant_id,
                offset: 4 * i as u32,
                size: 4,
            })
            .collect();
        let values = constants.map(|(_, value)| value);
        let data: &[u8] = bytemuck::cast_slice(&values);
        let specialization = vk::SpecializationInfo::default()
            .map_entries(&entries)
            .data(data);
        let stage = vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::COMPUTE)
            .module(module)
            .name(c"main")
            .specialization_info(&specialization);
        let info = vk::ComputePipelineCreateInfo::default()
            .stage(stage)
            .layout(layout);
        // SAFETY: all pointers in `info` outlive the call.
        let result = unsafe {
            self.device
                .create_compute_pipelines(vk::PipelineCache::null(), &[info], None)
        };
        // SAFETY: the module is no longer needed once the pipeline exists (or failed).
        unsafe { self.device.destroy_shader_module(module, None) };
        match result {
            Ok(pipelines) => Ok(pipelines[0]),
            Err((_, e)) => Err(vk_error("creating a compute pipeline")(e)),
        }
    }

    pub fn destroy_pipelines(&self, p: Pipelines) {
        // SAFETY: called only when no submitted work uses these objects.
        unsafe {
            for pipeline in p.kernels.into_iter().flatten() {
                self.device.destroy_pipeline(pipeline, None);
            }
            self.device.destroy_pipeline_layout(p.layout, None);
            self.device
                .destroy_descriptor_set_layout(p.set_layout, None);
        }
    }
}
