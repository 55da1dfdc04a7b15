//! The kernels read the scene's arrays through texel buffers, one decoder per array
//! generated from `src/abi`, and a scene's few spheres and planes from a uniform block.
//! The layout kernel copies each array through the function the kernels read it by; the
//! copy must be the array's bytes, through storage texel buffers (where the device has
//! them) and through uniform ones.

use bytemuck::{Pod, Zeroable};

use crate::abi::{ANALYTIC_PLANES, ANALYTIC_SPHERES, Binding, GpuPlane, GpuSphere};
use crate::gpu::upload::scene_arrays;
use crate::gpu::{ContextOptions, Renderer, TexelBuffers};
use crate::test_support::{assert_no_validation_messages, gpu_renderer, validated_gpu_renderer};
use crate::{PreparedScene, RenderOptions, prepare};

/// Three elements at least, every 32-bit word distinct (and a finite float, which a
/// float copy keeps bit for bit): a field read from another's place shows.
fn fill<T: Pod + Zeroable>(array: &mut Vec<T>, first_word: &mut u32) {
    while array.len() < 3 {
        array.push(T::zeroed());
    }
    for word in bytemuck::cast_slice_mut::<T, u32>(array) {
        *word = (1.0 + *first_word as f32).to_bits();
        *first_word += 1;
    }
}

/// The bytes of the scene's array at `binding` as they are uploaded.
fn uploaded(scene: &PreparedScene, binding: Binding) -> Vec<u8> {
    let array = scene_arrays(scene)
        .into_iter()
        .find(|a| a.binding == binding);
    array.map_or_else(Vec::new, |a| a.bytes.to_vec())
}

#[test]
fn every_load_function_reads_back_the_bytes_uploaded() {
    for uniform_texel_buffers in [false, true] {
        let options = ContextOptions {
            validation: true,
            uniform_texel_buffers,
            ..ContextOptions::default()
        };
        let Some(mut renderer) = gpu_renderer(&options, "the load-function test") else {
            return;
        };
        assert_eq!(
            renderer.context().texel_buffers == TexelBuffers::Uniform,
            uniform_texel_buffers || !renderer.context().info.storage_texel_buffers
        );
        load_functions_read_back(&mut renderer);
    }
    assert_no_validation_messages("every_load_function_reads_back_the_bytes_uploaded");
}

fn load_functions_read_back(renderer: &mut Renderer) {
    let scene = crate::scene::builtin::default_scene().unwrap();
    let mut prepared = prepare(&scene, &RenderOptions::default()).unwrap();
    let p = &mut prepared;
    let mut word = 0;
    fill(&mut p.wide_nodes, &mut word);
    fill(&mut p.triangles, &mut word);
    fill(&mut p.triangle_indices, &mut word);
    fill(&mut p.vertices, &mut word);
    fill(&mut p.vertex_materials, &mut word);
    fill(&mut p.materials, &mut word);
    fill(&mut p.lights, &mut word);
    fill(&mut p.spheres, &mut word);
    fill(&mut p.planes, &mut word);
    fill(&mut p.textures, &mut word);
    let mut texels = vec![0u32; 2];
    fill(&mut texels, &mut word);
    let mut more_texels = vec![0u32; 3];
    fill(&mut more_texels, &mut word);
    p.texels = vec![texels.into(), more_texels.into()];
    fill(&mut p.material_maps, &mut word);
    fill(&mut p.texture_slots, &mut word);
    fill(&mut p.vertex_attributes, &mut word);
    let bindings: Vec<Binding> = Binding::ALL
        .iter()
        .copied()
        .filter(|b| b.texel_format().is_some())
        .collect();
    assert_eq!(
        bindings.len(),
        14,
        "a texel binding this test does not fill"
    );
    let texels = renderer.context().texel_buffers;
    for binding in bindings {
        let copy = renderer.copy_through_loaders(&prepared, binding).unwrap();
        assert_eq!(
            copy,
            uploaded(&prepared, binding),
            "{binding:?} reads differently from its bytes through {texels:?} texel buffers"
        );
    }
}

/// A scene with more spheres and planes than `GpuAnalytic` holds: `load_sphere` and
/// `load_plane` read their texel buffers, and still the bytes uploaded. (The test above
/// reads the default scene's few from the uniform block.)
#[test]
fn sphere_and_plane_loaders_read_past_the_uniform_block() {
    let Some(mut renderer) =
        validated_gpu_renderer("the load-function test past the uniform block")
    else {
        return;
    };
    let scene = crate::scene::builtin::default_scene().unwrap();
    let mut prepared = prepare(&scene, &RenderOptions::default()).unwrap();
    prepared
        .spheres
        .resize(ANALYTIC_SPHERES + 1, GpuSphere::default());
    prepared
        .planes
        .resize(ANALYTIC_PLANES + 3, GpuPlane::default());
    let mut word = 0;
    fill(&mut prepared.spheres, &mut word);
    fill(&mut prepared.planes, &mut word);
    for binding in [Binding::Spheres, Binding::Planes] {
        let copy = renderer.copy_through_loaders(&prepared, binding).unwrap();
        assert_eq!(
            copy,
            uploaded(&prepared, binding),
            "{binding:?} reads differently from its bytes"
        );
    }
    assert_no_validation_messages("sphere_and_plane_loaders_read_past_the_uniform_block");
}
