//! The kernels read the scene's arrays through texel buffers, one `load_*` function per
//! struct in shaders/common.glsl, and a scene's few spheres and planes from a uniform
//! block. The layout kernel copies each array through its function; the copy must be
//! the array's bytes.

mod common;

use bytemuck::{Pod, Zeroable};
use specula::bvh::{dequantize_node, node_grid};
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
    // The nodes are read from their GPU form, a box on a grid with first and count packed:
    // boxes whose six coordinates land on six different cells (distinct words would
    // step every axis alike, and a swap of two axes would not show), a grid over all of
    // them, and first and count that fit the packing.
    let mut all = p.nodes[0];
    for (i, node) in p.nodes.iter_mut().enumerate() {
        let i_f = i as f32;
        node.aabb_min = [i_f, 1.7 * i_f + 0.3, 2.9 * i_f + 0.6];
        node.aabb_max = [i_f + 0.5, 1.7 * i_f + 1.4, 2.9 * i_f + 2.3];
        node.first = 7 * i as u32 + 1;
        node.count = i as u32 % (NODE_MAX_COUNT + 1);
        for axis in 0..3 {
            all.aabb_min[axis] = all.aabb_min[axis].min(node.aabb_min[axis]);
            all.aabb_max[axis] = all.aabb_max[axis].max(node.aabb_max[axis]);
        }
    }
    (p.frame.bvh_origin, p.frame.bvh_cell) = node_grid(&all);
    let bindings: Vec<u32> = (0..BINDING_COUNT)
        .filter(|&b| texel_format(b).is_some())
        .collect();
    assert_eq!(
        bindings.len(),
        11,
        "a texel binding this test does not fill"
    );
    let grid = (prepared.frame.bvh_origin, prepared.frame.bvh_cell);
    let nodes_read: Vec<GpuBvhNode> = prepared
        .gpu_nodes()
        .iter()
        .map(|n| dequantize_node(n, grid))
        .collect();
    for binding in bindings {
        let copy = renderer.copy_through_loaders(&prepared, binding).unwrap();
        let expected = if binding == BINDING_NODES {
            bytemuck::cast_slice(&nodes_read).to_vec()
        } else {
            scene_array(&prepared, binding).to_vec()
        };
        assert_eq!(
            copy, expected,
            "binding {binding} reads differently from its bytes"
        );
    }
    common::assert_no_validation_messages("every_load_function_reads_back_the_bytes_uploaded");
}

/// A scene with more spheres and planes than `GpuAnalytic` holds: `load_sphere` and
/// `load_plane` read their texel buffers, and still the bytes uploaded. (The test above
/// reads the default scene's few from the uniform block.)
#[test]
fn sphere_and_plane_loaders_read_past_the_uniform_block() {
    let Some(mut renderer) =
        common::validated_gpu_renderer("the load-function test past the uniform block")
    else {
        return;
    };
    let scene = specula::scene::builtin::default_scene().unwrap();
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
    for binding in [BINDING_SPHERES, BINDING_PLANES] {
        let copy = renderer.copy_through_loaders(&prepared, binding).unwrap();
        assert_eq!(
            copy,
            scene_array(&prepared, binding),
            "binding {binding} reads differently from its bytes"
        );
    }
    common::assert_no_validation_messages("sphere_and_plane_loaders_read_past_the_uniform_block");
}
