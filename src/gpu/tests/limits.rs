//! The GPU backend at the edges of a device: buffers over `maxStorageBufferRange` or
//! `maxTexelBufferElements`, an image bound in bands, uploads written in place or staged,
//! the scene read through storage or uniform texel buffers, and no device at all.

use crate::compare::compare;
use crate::gpu::TexelBuffers;
use crate::gpu::{ContextOptions, Renderer};
use crate::{PreparedScene, RenderOptions, prepare};

fn renderer(limit: Option<u64>) -> Option<Renderer> {
    renderer_with(ContextOptions {
        validation: true,
        storage_buffer_limit: limit,
        ..ContextOptions::default()
    })
}

fn renderer_with(options: ContextOptions) -> Option<Renderer> {
    crate::test_support::gpu_renderer(&options, "the GPU limit tests")
}

/// The default renderer and one with `change` made to its options, both validated.
fn default_and(change: impl FnOnce(&mut ContextOptions)) -> Option<(Renderer, Renderer)> {
    let mut options = ContextOptions {
        validation: true,
        ..ContextOptions::default()
    };
    change(&mut options);
    Some((renderer(None)?, renderer_with(options)?))
}

#[test]
fn a_storage_buffer_over_the_limit_is_refused_with_the_numbers() {
    // The default scene's Gouraud mesh has 14.1 KiB of vertex colours, the one array of
    // its scene still bound as a storage buffer.
    let Some(mut renderer) = renderer(Some(4096)) else {
        return;
    };
    let scene = crate::scene::builtin::default_scene().unwrap();
    let prepared = prepare(&scene, &RenderOptions::default()).unwrap();
    let message = renderer.render(&prepared).unwrap_err().to_string();
    assert!(message.contains("too large"), "{message}");
    assert!(message.contains("maxStorageBufferRange"), "{message}");
    // The array's size and the limit, each where it belongs.
    assert!(
        message.contains("vertex colours buffer needs 14.1 KiB, the device allows 4.0 KiB"),
        "{message}"
    );
}

#[test]
fn a_texel_buffer_over_the_limit_is_refused_with_the_numbers() {
    let Some(mut renderer) = renderer_with(ContextOptions {
        texel_buffer_limit: Some(64),
        ..ContextOptions::default()
    }) else {
        return;
    };
    let scene = crate::scene::builtin::default_scene().unwrap();
    let prepared = prepare(&scene, &RenderOptions::default()).unwrap();
    // Five texels a node (GpuWideNode).
    let texels = 5 * prepared.wide_nodes.len();
    assert!(
        texels > 64,
        "the default scene's tree needs more than 64 texels"
    );
    let message = renderer.render(&prepared).unwrap_err().to_string();
    assert!(message.contains("too large"), "{message}");
    assert!(message.contains("maxTexelBufferElements"), "{message}");
    assert!(
        message.contains(&format!("BVH nodes buffer needs {texels} texels")),
        "{message}"
    );
}

#[test]
fn a_scene_over_the_device_memory_is_refused_before_upload() {
    let Some(mut renderer) = renderer_with(ContextOptions {
        device_memory_limit: Some(1 << 20),
        ..ContextOptions::default()
    }) else {
        return;
    };
    let scene = crate::scene::builtin::default_scene().unwrap();
    let prepared = prepare(&scene, &RenderOptions::default()).unwrap();
    let message = renderer.render(&prepared).unwrap_err().to_string();
    assert!(message.contains("of device-local memory"), "{message}");
    assert!(message.contains("1.0 MiB"), "{message}");
}

/// The default scene at 1024 × 1024, whole and as tile `tile` of eight.
fn whole_and_tile(tile: u32) -> (PreparedScene, PreparedScene) {
    let scene = crate::scene::builtin::default_scene().unwrap();
    let options = |crop| RenderOptions {
        width: Some(1024),
        height: Some(1024),
        crop,
        ..RenderOptions::default()
    };
    let crop = crate::prepare::Crop::tile(tile, 8, 1024, 1024).unwrap();
    (
        prepare(&scene, &options(None)).unwrap(),
        prepare(&scene, &options(Some(crop))).unwrap(),
    )
}

#[test]
fn a_tile_counts_only_its_own_output_rows() {
    let (whole, tile) = whole_and_tile(0);
    // 896 rows of 1024 pixels of four floats fewer.
    assert_eq!(
        Renderer::device_bytes(&whole) - Renderer::device_bytes(&tile),
        896 * 1024 * 16
    );
}

#[test]
fn a_tile_renders_where_its_whole_frame_would_not_fit() {
    // The frame's output alone needs 16 MiB; an eighth of it fits in 8 MiB with the scene.
    let Some(mut renderer) = renderer_with(ContextOptions {
        device_memory_limit: Some(8 << 20),
        ..ContextOptions::default()
    }) else {
        return;
    };
    let (whole, tile) = whole_and_tile(3);
    let message = renderer.render(&whole).unwrap_err().to_string();
    assert!(message.contains("of device-local memory"), "{message}");
    let (image, _) = renderer.render(&tile).expect("the tile fits");
    assert_eq!((image.width, image.height), (1024, 128));
}

/// A sphere over a plane: every scene buffer fits a 64 KiB storage-buffer limit.
fn small_scene() -> crate::Scene {
    crate::scene::toml::parse(
        r#"
        [camera]
        eye = [0.0, 2.0, 5.0]
        [[sphere]]
        center = [0.0, 1.0, 0.0]
        radius = 1.0
        [[plane]]
        normal = [0.0, 1.0, 0.0]
        [[light]]
        position = [1.0, 3.0, 2.0, 1.0]
        "#,
        std::path::Path::new("bands.toml"),
        std::path::Path::new("."),
    )
    .unwrap()
}

#[test]
fn output_bands_count_whole_against_the_device_memory() {
    // 64 KiB of storage buffer holds 25 rows of 160 pixels, so 100 rows are bound as
    // seven bands of 16: 112 rows allocated, 12 more than the image has.
    let options = RenderOptions {
        width: Some(160),
        height: Some(100),
        ..RenderOptions::default()
    };
    let prepared = prepare(&small_scene(), &options).unwrap();
    let unbanded = Renderer::device_bytes(&prepared);
    let banded = unbanded + 12 * 160 * 16;
    let with_memory = |bytes| {
        renderer_with(ContextOptions {
            validation: true,
            storage_buffer_limit: Some(64 * 1024),
            device_memory_limit: Some(bytes),
            ..ContextOptions::default()
        })
    };
    let Some(mut short) = with_memory(banded - 1) else {
        return;
    };
    let message = short.render(&prepared).unwrap_err().to_string();
    assert!(message.contains("of device-local memory"), "{message}");
    let mut enough = with_memory(banded).expect("a device");
    enough.render(&prepared).expect("the banded image fits");
}

#[test]
fn an_image_bound_in_bands_equals_the_cpu_image() {
    // 64 KiB holds 25 rows of 160 pixels: bands of 16 rows, eight of them.
    let Some(mut renderer) = renderer(Some(64 * 1024)) else {
        return;
    };
    renders_small_scene_as_the_cpu_does(&mut renderer, (160, 120), "bands");
    crate::test_support::assert_no_validation_messages(
        "an_image_bound_in_bands_equals_the_cpu_image",
    );
}

/// [`small_scene`] at `width` × `height` on `renderer` and on the CPU: within 2/255.
fn renders_small_scene_as_the_cpu_does(
    renderer: &mut Renderer,
    (width, height): (u32, u32),
    what: &str,
) {
    let options = RenderOptions {
        width: Some(width),
        height: Some(height),
        ..RenderOptions::default()
    };
    let prepared = prepare(&small_scene(), &options).unwrap();
    let (gpu, _) = renderer.render(&prepared).unwrap();
    let (cpu, _) = crate::cpu::render(&prepared, &|_| {});
    let c = compare(&gpu, &cpu, false, &[2]);
    assert!(
        c.max_difference <= 2,
        "{what} differ from the CPU image: {c:?}"
    );
}

#[test]
fn a_staged_upload_renders_and_traces_what_an_upload_in_place_does() {
    // On lavapipe the default renderer writes in place and the other stages, as a
    // discrete GPU does; on a discrete GPU both stage, and the test only checks that.
    let Some((mut in_place, mut staged)) = default_and(|o| o.staged_upload = true) else {
        return;
    };
    assert!(!staged.context().uploads_in_place());
    assert_eq!(
        in_place.context().uploads_in_place(),
        in_place.context().info.shares_host_memory(),
        "a device in the host's memory is written in place"
    );
    renders_and_traces_alike(&mut in_place, &mut staged, "the two uploads");
    crate::test_support::assert_no_validation_messages(
        "a_staged_upload_renders_and_traces_what_an_upload_in_place_does",
    );
}

/// Renders the Duck and traces its random rays with both renderers: the same pixels
/// and hits, bit for bit. Every array the device reads is used: a textured mesh (BVH,
/// triangles, vertices, texels) shaded Gouraud (vertex materials and the vertex pass),
/// and an output beside the image from the second render kernel.
fn renders_and_traces_alike(a: &mut Renderer, b: &mut Renderer, what: &str) {
    let scene = crate::Scene::load(std::path::Path::new("tests/data/Duck/Duck.gltf")).unwrap();
    let options = RenderOptions {
        width: Some(64),
        height: Some(48),
        shading: Some(crate::scene::ShadingMode::Gouraud),
        ..RenderOptions::default()
    };
    let prepared = prepare(&scene, &options).unwrap();
    assert!(!prepared.textures.is_empty() && prepared.has_gouraud());
    for aov in [crate::abi::Aov::Color, crate::abi::Aov::Normal] {
        let (image_a, _) = a.render_aov(&prepared, aov).unwrap();
        let (image_b, _) = b.render_aov(&prepared, aov).unwrap();
        assert_eq!(
            image_a.pixels, image_b.pixels,
            "{what} render output {aov:?} differently"
        );
        assert!(
            image_a.pixels.iter().any(|p| p.max_element() > 0.0),
            "output {aov:?} is black"
        );
    }
    let bounds = scene.bounds();
    let rays =
        crate::bench::BenchScene::new("Duck".into(), &prepared, (bounds.min, bounds.max), 5000);
    let mode = crate::abi::Query::Closest;
    let (hits_a, _) = a.trace(&prepared, &rays.random, mode).unwrap();
    let (hits_b, _) = b.trace(&prepared, &rays.random, mode).unwrap();
    assert_eq!(hits_a, hits_b, "{what} trace different hits");
    assert!(hits_a.iter().any(|h| h.kind != 0), "no ray hits anything");
}

#[test]
fn uniform_texel_buffers_render_and_trace_what_storage_ones_do() {
    // The kernels read the scene's arrays through storage texel buffers where the device
    // has the descriptors (lavapipe does), else through uniform ones: the same words,
    // so the same pixels and hits, bit for bit.
    let Some((mut storage, mut uniform)) = default_and(|o| o.uniform_texel_buffers = true) else {
        return;
    };
    assert_eq!(uniform.context().texel_buffers, TexelBuffers::Uniform);
    renders_and_traces_alike(&mut storage, &mut uniform, "the two bindings");
    crate::test_support::assert_no_validation_messages(
        "uniform_texel_buffers_render_and_trace_what_storage_ones_do",
    );
}

#[test]
fn an_image_too_wide_for_one_band_row_is_refused() {
    let Some(mut renderer) = renderer(Some(64 * 1024)) else {
        return;
    };
    let scene = crate::scene::builtin::default_scene().unwrap();
    let options = RenderOptions {
        width: Some(4096),
        height: Some(64),
        ..RenderOptions::default()
    };
    let prepared = prepare(&scene, &options).unwrap();
    let message = renderer.render(&prepared).unwrap_err().to_string();
    assert!(
        message.contains("image width 4096 is too large"),
        "{message}"
    );
}

#[test]
fn one_workgroup_a_dispatch_renders_and_traces_what_the_device_limit_does() {
    // The Gouraud pass covers the Duck's vertices in dispatches of one workgroup each,
    // each starting at its own vertex, and the 5000 random rays take two dispatches of
    // refilled invocations (tests/gpu_trace.rs slices the trace kernel's lists further).
    let Some((mut whole, mut sliced)) = default_and(|o| o.dispatch_group_limit = Some(1)) else {
        return;
    };
    assert_eq!(sliced.context().info.max_compute_work_group_count[0], 1);
    renders_and_traces_alike(&mut whole, &mut sliced, "the two dispatch limits");
    crate::test_support::assert_no_validation_messages(
        "one_workgroup_a_dispatch_renders_and_traces_what_the_device_limit_does",
    );
}

#[test]
fn the_order_of_a_dispatchs_rows_is_a_permutation() {
    // The oracle: marking each row's work, every row's work exactly once.
    for rows in (1..=4096).chain([65534, 65535]) {
        let stride = crate::gpu::group_stride(rows);
        let mut done = vec![false; rows as usize];
        for y in 0..rows {
            // As the kernels compute it, in 32 bits.
            let work = y.checked_mul(stride).expect("no overflow") % rows;
            assert!(!done[work as usize], "{rows} rows: work {work} twice");
            done[work as usize] = true;
        }
    }
}

#[test]
fn each_threads_rows_spread_over_the_whole_tile_or_list() {
    // lavapipe gives each of its threads a contiguous range of a dispatch's rows of
    // workgroups: a whole tile's 32, or a trace's hundreds. Each range's works should
    // fall in every quarter of the tile or list about equally, not in its top or bottom.
    for rows in [32u32, 57, 506, 4096] {
        let stride = crate::gpu::group_stride(rows);
        for threads in 2..=4u32 {
            let share = rows / threads;
            for t in 0..threads {
                let mut per_quarter = [0u32; 4];
                for y in t * share..(t + 1) * share {
                    per_quarter[(4 * (y * stride % rows) / rows) as usize] += 1;
                }
                let even = share / 4;
                assert!(
                    per_quarter
                        .iter()
                        .all(|&n| n.abs_diff(even) <= (even / 8).max(2)),
                    "{rows} rows, {threads} threads, thread {t}: {per_quarter:?}"
                );
            }
        }
    }
}

#[test]
fn an_image_wider_than_a_tile_equals_the_cpu_image() {
    // Two tiles side by side on any device: wider than a tile on lavapipe
    // (CPU_TILE_SIZE), and sixteen on a GPU, each dispatched at its own origin.
    let Some(mut renderer) = renderer(None) else {
        return;
    };
    let width = crate::gpu::CPU_TILE_SIZE + 104;
    renders_small_scene_as_the_cpu_does(&mut renderer, (width, 12), "tiles");
    crate::test_support::assert_no_validation_messages(
        "an_image_wider_than_a_tile_equals_the_cpu_image",
    );
}
