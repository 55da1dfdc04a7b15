//! `specula info` and `specula devices`: what a scene holds, and the Vulkan devices.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};

use specula::BvhPreset;
use specula::{RenderOptions, gpu, prepare};

use super::load_scene;

pub(super) fn devices() -> Result<()> {
    let devices = gpu::list_devices()?;
    if devices.is_empty() {
        bail!("no Vulkan device with a compute queue (install mesa-vulkan-drivers for lavapipe)");
    }
    for d in devices {
        outln!(
            "{}: {} ({}, Vulkan {}, driver {})",
            d.index,
            d.name,
            d.device_type,
            d.api_version,
            d.driver
        );
        outln!(
            "   maxStorageBufferRange {} MiB, maxTexelBufferElements {}, maxComputeWorkGroupCount {:?}, maxComputeWorkGroupInvocations {}, maxPushConstantsSize {}, subgroup size {}, timestamp period {} ns, device-local memory {} MiB, scene arrays in {} texel buffers",
            d.max_storage_buffer_range >> 20,
            d.max_texel_buffer_elements,
            d.max_compute_work_group_count,
            d.max_compute_work_group_invocations,
            d.max_push_constants_size,
            d.subgroup_size,
            d.timestamp_period_ns,
            d.device_local_bytes >> 20,
            d.texel_buffers().name()
        );
    }
    Ok(())
}

pub(super) fn info(path: &Path, preset: BvhPreset, allowed: &[PathBuf]) -> Result<()> {
    let scene = load_scene(Some(path), None, allowed, None)?;
    let start = Instant::now();
    let prepared = prepare(
        &scene,
        &RenderOptions {
            bvh_preset: preset,
            ..RenderOptions::default()
        },
    )
    .with_context(|| format!("{}: preparing the scene", path.display()))?;
    let prepare_time = start.elapsed();
    let bounds = scene.bounds();
    outln!("scene:      {}", path.display());
    outln!("image:      {}x{}", scene.width, scene.height);
    outln!(
        "geometry:   {} triangles in {} meshes, {} vertices, {} spheres, {} planes",
        scene.triangle_count(),
        scene.meshes.len(),
        prepared.vertex_count(),
        scene.spheres.len(),
        scene.planes.len()
    );
    outln!("lights:     {}", scene.lights.len());
    outln!("materials:  {}", scene.materials.len());
    if bounds.is_empty() {
        outln!("bounds:     empty");
    } else {
        outln!(
            "bounds:     [{:.4}, {:.4}, {:.4}] to [{:.4}, {:.4}, {:.4}]",
            bounds.min.x,
            bounds.min.y,
            bounds.min.z,
            bounds.max.x,
            bounds.max.y,
            bounds.max.z
        );
    }
    let trees = prepared.trees();
    outln!(
        "bvh:        {} nodes, depth {}; GPU {} eight-wide nodes, depth {}; preset {}, built in {:.3} s for the CPU, {:.3} s for the GPU (prepare {:.3} s)",
        trees.binary_nodes,
        trees.binary_depth,
        trees.wide_nodes,
        trees.wide_depth,
        trees.preset.name(),
        trees.cpu_build.as_secs_f64(),
        trees.gpu_build.as_secs_f64(),
        prepare_time.as_secs_f64()
    );
    let (bvh_bytes, triangle_bytes) = (trees.wide_bytes, trees.wide_triangle_bytes);
    let buffer_bytes = gpu::Renderer::scene_buffer_bytes(&prepared);
    let per_triangle = |bytes: u64| bytes as f64 / prepared.triangle_count().max(1) as f64;
    outln!(
        "device:     BVH {} + triangles {} ({:.0} B a triangle); all scene buffers {} ({:.0} B a triangle)",
        specula::units::human_bytes(bvh_bytes),
        specula::units::human_bytes(triangle_bytes),
        per_triangle(bvh_bytes + triangle_bytes),
        specula::units::human_bytes(buffer_bytes),
        per_triangle(buffer_bytes)
    );
    Ok(())
}
