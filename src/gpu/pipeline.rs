//! The compute pipelines: one pipeline layout for the one descriptor set and the push
//! constants, and a pipeline for each kernel, specialised for the scene
//! ([`GpuSpecialization`]) and made when a run first needs it.

use ash::vk;

use super::context::Context;
use super::vk_error;
use crate::abi::{
    ALPHA_BLEND, ANALYTIC_PLANES, ANALYTIC_SPHERES, GpuMaterial, GpuSpecialization, GpuStruct,
    Kernel, LIGHT_AREA_RECT, LIGHT_AREA_SPHERE, NO_MAPS, NO_TEXTURE, PUSH_CONSTANT_BYTES,
    SLOT_METALLIC_ROUGHNESS, SpecBool,
};
use crate::error::Error;
use crate::prepare::PreparedScene;

/// Each kernel's SPIR-V (unoptimised, names kept) in [`Kernel`] order, reading the
/// scene's arrays through storage and through uniform texel buffers.
mod spirv {
    include!(concat!(env!("OUT_DIR"), "/spirv.rs"));
}

/// The SPIR-V of `kernel` as build.rs compiled it, with the scene's arrays read through
/// `texels` buffers.
pub(crate) fn spirv(kernel: Kernel, texels: super::texels::TexelBuffers) -> &'static [u8] {
    spirv::SPIRV[kernel as usize][texels.spirv_variant()]
}

/// What `scene` needs of the pipelines; `aov` is set per pipeline.
pub(super) fn specialization(scene: &PreparedScene) -> GpuSpecialization {
    // A glTF material whose metalness a texture varies may reflect where its factors
    // alone do not (a rough metal's texels may be smooth); a blended one is seen through.
    let varies_into_mirror = |m: &GpuMaterial| {
        // The maps are read with `get`: the layout test uploads materials of arbitrary words.
        let Some(maps) = scene.material_maps.get(m.maps as usize) else {
            return false;
        };
        let textured = scene
            .texture_slots
            .get(maps.first_slot.wrapping_add(SLOT_METALLIC_ROUGHNESS) as usize)
            .is_some_and(|slot| slot.texture != NO_TEXTURE);
        maps.pbr != 0 && (maps.transmission > 0.0 || (textured && maps.metallic > 0.0))
    };
    let whitted = scene.frame.max_depth > 0
        && scene.materials.iter().any(|m| {
            m.alpha_mode == ALPHA_BLEND
                || varies_into_mirror(m)
                || m.reflectivity
                    .iter()
                    .chain(&m.transparency)
                    .any(|&w| w > 0.0)
        });
    GpuSpecialization {
        stack_size: scene.wide_depth.max(1),
        feature_whitted: whitted.into(),
        feature_area_lights: scene
            .lights
            .iter()
            .any(|l| l.kind == LIGHT_AREA_RECT || l.kind == LIGHT_AREA_SPHERE)
            .into(),
        feature_textures: scene.materials.iter().any(|m| m.maps != NO_MAPS).into(),
        feature_transparent_shadows: (scene.frame.transparent_shadows != 0).into(),
        feature_aov: SpecBool(0),
        feature_gouraud: scene.has_gouraud().into(),
        feature_analytic: (!scene.spheres.is_empty() || !scene.planes.is_empty()).into(),
        sphere_count: super::upload::analytic_count(scene.spheres.len(), ANALYTIC_SPHERES),
        plane_count: super::upload::analytic_count(scene.planes.len(), ANALYTIC_PLANES),
        ray_stack_size: scene.frame.max_depth + 1,
    }
}

/// A pipeline: a kernel, and for the render kernel whether it writes an output beside
/// the image (`GpuSpecialization::feature_aov`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct Shader {
    pub kernel: Kernel,
    pub aov: bool,
}

impl Shader {
    pub const VERTEX: Shader = Shader::of(Kernel::Vertex);
    pub const TRACE: Shader = Shader::of(Kernel::Trace);
    #[cfg(test)]
    pub const LAYOUT: Shader = Shader::of(Kernel::Layout);

    const fn of(kernel: Kernel) -> Shader {
        Shader { kernel, aov: false }
    }

    /// The render kernel, for the image or an output beside it.
    pub const fn render(aov: bool) -> Shader {
        Shader {
            kernel: Kernel::Render,
            aov,
        }
    }

    /// Where [`Pipelines`] keeps it.
    const fn slot(self) -> usize {
        match (self.kernel, self.aov) {
            (Kernel::Render, true) => SHADERS - 1,
            (kernel, _) => kernel as usize,
        }
    }
}

/// Pipelines there can be: every kernel, and the render kernel's outputs beside the image.
const SHADERS: usize = crate::abi::KERNELS.len() + 1;

/// The layouts for one [`GpuSpecialization`], and the pipelines made so far. Each
/// pipeline is made when a run first needs it: creating one takes lavapipe a noticeable
/// time, even from its cache.
pub(super) struct Pipelines {
    pub set_layout: vk::DescriptorSetLayout,
    pub layout: vk::PipelineLayout,
    made: [Option<vk::Pipeline>; SHADERS],
    pub specialization: GpuSpecialization,
}

impl Pipelines {
    /// The pipeline of `shader`; an error when it was not made for this run.
    pub fn get(&self, shader: Shader) -> Result<vk::Pipeline, Error> {
        self.made[shader.slot()]
            .ok_or_else(|| Error::Gpu(format!("the {shader:?} pipeline was not made")))
    }
}

impl Context {
    pub(super) fn create_pipelines(
        &self,
        specialization: GpuSpecialization,
    ) -> Result<Pipelines, Error> {
        let set_layout = self.create_set_layout()?;
        let push_range = vk::PushConstantRange {
            stage_flags: vk::ShaderStageFlags::COMPUTE,
            offset: 0,
            size: PUSH_CONSTANT_BYTES as u32,
        };
        let layouts = [set_layout];
        let layout_info = vk::PipelineLayoutCreateInfo::default()
            .set_layouts(&layouts)
            .push_constant_ranges(std::slice::from_ref(&push_range));
        // SAFETY: a valid create info; destroyed in `destroy_pipelines`.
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
            made: [None; SHADERS],
            specialization,
        })
    }

    /// Makes the pipeline of `shader` in `pipelines` unless it exists.
    pub(super) fn create_shader(
        &self,
        pipelines: &mut Pipelines,
        shader: Shader,
    ) -> Result<(), Error> {
        if pipelines.made[shader.slot()].is_none() {
            let specialization = GpuSpecialization {
                feature_aov: shader.aov.into(),
                ..pipelines.specialization
            };
            let spv = spirv(shader.kernel, self.texel_buffers);
            let pipeline = self.create_compute_pipeline(pipelines.layout, spv, &specialization)?;
            pipelines.made[shader.slot()] = Some(pipeline);
        }
        Ok(())
    }

    fn create_compute_pipeline(
        &self,
        layout: vk::PipelineLayout,
        spv: &[u8],
        specialization: &GpuSpecialization,
    ) -> Result<vk::Pipeline, Error> {
        let words = ash::util::read_spv(&mut std::io::Cursor::new(spv))
            .map_err(|e| Error::Gpu(format!("embedded SPIR-V is invalid: {e}")))?;
        let module_info = vk::ShaderModuleCreateInfo::default().code(&words);
        // SAFETY: the SPIR-V was produced by glslang at build time.
        let module = unsafe { self.device.create_shader_module(&module_info, None) }
            .map_err(vk_error("creating a shader module"))?;
        // Each field is the specialization constant of its place (abi::GpuSpecialization).
        let entries: Vec<vk::SpecializationMapEntry> = GpuSpecialization::LAYOUT
            .fields
            .iter()
            .enumerate()
            .map(|(id, field)| vk::SpecializationMapEntry {
                constant_id: id as u32,
                offset: field.offset as u32,
                size: field.ty.size(),
            })
            .collect();
        let info = vk::SpecializationInfo::default()
            .map_entries(&entries)
            .data(bytemuck::bytes_of(specialization));
        let stage = vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::COMPUTE)
            .module(module)
            .name(c"main")
            .specialization_info(&info);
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

    pub(super) fn destroy_pipelines(&self, p: Pipelines) {
        // SAFETY: called only when no submitted work uses these objects.
        unsafe {
            for pipeline in p.made.into_iter().flatten() {
                self.device.destroy_pipeline(pipeline, None);
            }
            self.device.destroy_pipeline_layout(p.layout, None);
            self.device
                .destroy_descriptor_set_layout(p.set_layout, None);
        }
    }
}
