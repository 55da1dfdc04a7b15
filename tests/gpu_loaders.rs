//! The kernels read the scene's arrays through texel buffers, one `load_*` function per
//! struct in shaders/common.glsl. The layout kernel copies each array through its
//! function; the copy must be the array's bytes.

mod common;

use bytemuck::{Pod, Zeroable};
use specula::gpu::pipeline::texel_format;
use specula::gpu::render::scene_array;
use specula::layout::*;
use specula::{RenderOptions, prepare};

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

#[test]
fn every_load_function_reads_back_the_bytes_uploaded() {
    let Some(mut renderer) = common::validated_gpu_renderer("the load-function test") else {
        return;
    };
    let scene = specula::scene::builtin::default_scene().unwrap();
    let mut prepared = prepare(&scene, &RenderOptions::default()).unwrap();
    let p = &mut prepared;
    let mut word = 0;
    fill(&mut p.nodes, &mut word);
    fill(&mut p.triangles, &mut word);
    fill(&mut p.triangle_indices, &mut word);
    fill(&mut p.vertices, &mut word);
    fill(&mut p.vertex_materials, &mut word);
    fill(&mut p.materials, &mut word);
    fill(&mut p.lights, &mut word);
    fill(&mut p.spheres, &mut word);
    fill(&mut p.planes, &mut word);
    fill(&mut p.textures, &mut word);
    fill(&mut p.texels, &mut word);
    let bindings: Vec<u32> = (0..BINDING_COUNT)
        .filter(|&b| texel_format(b).is_some())
        .collect();
    assert_eq!(
        bindings.len(),
        11,
        "a texel binding this test does not fill"
    );
    for binding in bindings {
        let copy = renderer.copy_through_loaders(&prepared, binding).unwrap();
        assert_eq!(
            copy,
            scene_array(&prepared, binding),
            "binding {binding} reads differently from its bytes"
        );
    }
    common::assert_no_validation_messages();
}
