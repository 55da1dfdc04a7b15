//! `specula info` and `specula devices`: what a scene holds, and the Vulkan devices.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};

use glam::Vec3;
use serde_json::json;

use specula::BvhPreset;
use specula::scene::{AlphaMode, AreaShape, Camera, Light, LightKind, Material, Projection};
use specula::{RenderOptions, gpu, prepare};

use super::load_scene;

pub(super) fn devices(json: bool) -> Result<()> {
    let devices = gpu::list_devices()?;
    if devices.is_empty() {
        bail!("no Vulkan device with a compute queue (install mesa-vulkan-drivers for lavapipe)");
    }
    if json {
        let list: Vec<_> = devices
            .iter()
            .map(|d| {
                json!({
                    "index": d.index,
                    "name": d.name,
                    "type": d.device_type,
                    "api_version": d.api_version,
                    "driver": d.driver,
                    "max_storage_buffer_range": d.max_storage_buffer_range,
                    "max_texel_buffer_elements": d.max_texel_buffer_elements,
                    "max_compute_work_group_count": d.max_compute_work_group_count,
                    "max_compute_work_group_invocations": d.max_compute_work_group_invocations,
                    "max_push_constants_size": d.max_push_constants_size,
                    "subgroup_size": d.subgroup_size,
                    "timestamp_period_ns": d.timestamp_period_ns,
                    "device_local_bytes": d.device_local_bytes,
                    "texel_buffers": d.texel_buffers().name(),
                })
            })
            .collect();
        outln!("{}", json!(list));
        return Ok(());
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

/// An f32 in JSON as it reads in the scene (0.3, not 0.30000001192092896).
fn f(x: f32) -> serde_json::Value {
    x.to_string()
        .parse::<f64>()
        .ok()
        .and_then(serde_json::Number::from_f64)
        .map_or(serde_json::Value::Null, serde_json::Value::Number)
}

fn a(v: Vec3) -> serde_json::Value {
    serde_json::Value::Array(v.to_array().into_iter().map(f).collect())
}

/// `n` and the noun, singular or plural.
fn count(n: usize, one: &str, many: &str) -> String {
    if n == 1 {
        format!("1 {one}")
    } else {
        format!("{n} {many}")
    }
}

fn v3(v: Vec3) -> String {
    format!("[{:.4}, {:.4}, {:.4}]", v.x, v.y, v.z)
}

fn camera_words(c: &Camera) -> String {
    let lens = match c.projection {
        Projection::Perspective { fov_y_deg } => format!("perspective, {fov_y_deg:.2}° vertical"),
        Projection::Orthographic { half_height } => {
            format!("orthographic, half height {half_height:.4}")
        }
    };
    format!("{lens}, eye {} looking at {}", v3(c.eye), v3(c.target))
}

fn camera_json(c: &Camera) -> serde_json::Value {
    let (projection, value) = match c.projection {
        Projection::Perspective { fov_y_deg } => {
            ("perspective", json!({ "fov_y_deg": f(fov_y_deg) }))
        }
        Projection::Orthographic { half_height } => {
            ("orthographic", json!({ "half_height": f(half_height) }))
        }
    };
    json!({
        "projection": projection,
        "lens": value,
        "eye": a(c.eye),
        "target": a(c.target),
        "up": a(c.up),
    })
}

/// A light's type and where it is, in words and as JSON.
fn light_words(light: &Light) -> (&'static str, String) {
    match light.kind {
        LightKind::Directional { direction } => {
            ("directional", format!("toward {}", v3(direction)))
        }
        LightKind::Positional {
            position,
            spot,
            constant_attenuation: kc,
            linear_attenuation: kl,
            quadratic_attenuation: kq,
        } => {
            let attenuation = format!("attenuation {kc}, {kl}, {kq}");
            if spot.cutoff_deg == 180.0 {
                ("point", format!("at {}, {attenuation}", v3(position)))
            } else {
                (
                    "spot",
                    format!(
                        "at {} along {}, cutoff {}°, exponent {}, {attenuation}",
                        v3(position),
                        v3(spot.direction),
                        spot.cutoff_deg,
                        spot.exponent
                    ),
                )
            }
        }
        LightKind::GltfPoint { position, range } => (
            "glTF point",
            format!("at {}, range {}", v3(position), range_words(range)),
        ),
        LightKind::GltfSpot {
            position,
            direction,
            inner_cone_angle,
            outer_cone_angle,
            range,
        } => (
            "glTF spot",
            format!(
                "at {} along {}, cone {:.2}° to {:.2}°, range {}",
                v3(position),
                v3(direction),
                inner_cone_angle.to_degrees(),
                outer_cone_angle.to_degrees(),
                range_words(range)
            ),
        ),
        LightKind::Area { shape, samples, .. } => (
            "area",
            match shape {
                AreaShape::Rect {
                    corner,
                    edge_u,
                    edge_v,
                } => format!(
                    "rectangle at {} with edges {} and {}, {samples} samples",
                    v3(corner),
                    v3(edge_u),
                    v3(edge_v)
                ),
                AreaShape::Sphere { center, radius } => {
                    format!(
                        "sphere at {} of radius {radius}, {samples} samples",
                        v3(center)
                    )
                }
            },
        ),
    }
}

fn range_words(range: Option<f32>) -> String {
    range.map_or("unlimited".to_string(), |r| r.to_string())
}

pub(super) fn info(path: &Path, preset: BvhPreset, allowed: &[PathBuf], json: bool) -> Result<()> {
    let scene = load_scene(Some(path), None, allowed, None)?;
    super::print_warnings(&scene);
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
    let trees = prepared.trees();
    let (bvh_bytes, triangle_bytes) = (trees.wide_bytes, trees.wide_triangle_bytes);
    let buffer_bytes = gpu::Renderer::scene_buffer_bytes(&prepared);
    let per_triangle = |bytes: u64| bytes as f64 / prepared.triangle_count().max(1) as f64;
    let lights: Vec<(&str, String)> = scene.lights.iter().map(light_words).collect();

    if json {
        let report = json!({
            "scene": path.display().to_string(),
            "width": scene.width,
            "height": scene.height,
            "camera": camera_json(&scene.camera),
            "camera_index": scene.camera_index,
            "cameras": scene.cameras.iter().map(|c| json!({
                "index": c.index,
                "name": c.name,
                "camera": c.camera.as_ref().map(camera_json),
            })).collect::<Vec<_>>(),
            "triangles": scene.triangle_count(),
            "meshes": scene.meshes.len(),
            "vertices": prepared.vertex_count(),
            "spheres": scene.spheres.len(),
            "planes": scene.planes.len(),
            "lights": scene.lights.iter().zip(&lights).map(|(light, (kind, words))| json!({
                "type": kind,
                "description": words,
                "ambient": a(light.ambient),
                "diffuse": a(light.diffuse),
                "specular": a(light.specular),
            })).collect::<Vec<_>>(),
            "materials": scene.materials.iter().map(|m| json!({
                "name": m.name,
                "ambient": a(m.ambient),
                "diffuse": a(m.diffuse),
                "specular": a(m.specular),
                "shininess": f(m.shininess),
                "emission": a(m.emission),
                "reflectivity": a(m.reflectivity),
                "transparency": a(m.transparency),
                "ior": f(m.ior),
                "fresnel": m.fresnel,
                "texture": m.maps.base_color.map(|t| t.texture),
                "emission_texture": m.maps.emission.map(|t| t.texture),
                "metallic_roughness_texture": m.maps.metallic_roughness.map(|t| t.texture),
                "occlusion_texture": m.maps.occlusion.map(|t| t.texture),
                "normal_texture": m.maps.normal.map(|t| t.texture),
                "alpha": f(m.maps.alpha),
                "alpha_mode": match m.maps.alpha_mode {
                    AlphaMode::Opaque => "opaque",
                    AlphaMode::Mask { .. } => "mask",
                    AlphaMode::Blend => "blend",
                },
                "double_sided": m.maps.double_sided,
            })).collect::<Vec<_>>(),
            "textures": scene.textures.iter().map(|t| json!({
                "name": t.name,
                "width": t.width,
                "height": t.height,
            })).collect::<Vec<_>>(),
            "bounds": (!bounds.is_empty()).then(|| [a(bounds.min), a(bounds.max)]),
            "bvh": {
                "preset": trees.preset.name(),
                "binary_nodes": trees.binary_nodes,
                "binary_depth": trees.binary_depth,
                "wide_nodes": trees.wide_nodes,
                "wide_depth": trees.wide_depth,
                "cpu_build_seconds": trees.cpu_build.as_secs_f64(),
                "gpu_build_seconds": trees.gpu_build.as_secs_f64(),
                "prepare_seconds": prepare_time.as_secs_f64(),
            },
            "device_bytes": {
                "bvh": bvh_bytes,
                "triangles": triangle_bytes,
                "scene_buffers": buffer_bytes,
            },
        });
        outln!("{report}");
        return Ok(());
    }

    outln!("scene:      {}", path.display());
    outln!("image:      {}x{}", scene.width, scene.height);
    outln!("camera:     {}", camera_words(&scene.camera));
    if !scene.cameras.is_empty() {
        outln!(
            "cameras:    {} in the file (--camera N; * is the one rendered)",
            scene.cameras.len()
        );
        for c in &scene.cameras {
            let chosen = if scene.camera_index == Some(c.index) {
                "*"
            } else {
                " "
            };
            let name = c
                .name
                .as_deref()
                .map_or(String::new(), |n| format!(" \"{n}\""));
            let place = c
                .camera
                .as_ref()
                .map_or("used by no node".to_string(), camera_words);
            outln!("  {chosen}{}{name}: {place}", c.index);
        }
    }
    outln!(
        "geometry:   {} in {}, {}, {}, {}",
        count(scene.triangle_count(), "triangle", "triangles"),
        count(scene.meshes.len(), "mesh", "meshes"),
        count(prepared.vertex_count(), "vertex", "vertices"),
        count(scene.spheres.len(), "sphere", "spheres"),
        count(scene.planes.len(), "plane", "planes")
    );
    let mut kinds: Vec<(&str, usize)> = Vec::new();
    for (kind, _) in &lights {
        match kinds.iter_mut().find(|(k, _)| k == kind) {
            Some((_, n)) => *n += 1,
            None => kinds.push((kind, 1)),
        }
    }
    let by_kind: Vec<String> = kinds.iter().map(|(k, n)| format!("{n} {k}")).collect();
    outln!(
        "lights:     {} ({})",
        scene.lights.len(),
        by_kind.join(", ")
    );
    for (i, (light, (kind, words))) in scene.lights.iter().zip(&lights).enumerate() {
        outln!(
            "  {i}: {kind} {words}; ambient {}, diffuse {}, specular {}",
            v3(light.ambient),
            v3(light.diffuse),
            v3(light.specular)
        );
    }
    outln!("materials:  {}", scene.materials.len());
    for (i, m) in scene.materials.iter().enumerate() {
        let texture = m
            .maps
            .base_color
            .and_then(|t| scene.textures.get(t.texture as usize))
            .map_or(String::new(), |t| format!(", texture {}", t.name));
        outln!(
            "  {i} {}: ambient {}, diffuse {}, specular {}, shininess {}{texture}",
            m.name,
            v3(m.ambient),
            v3(m.diffuse),
            v3(m.specular),
            m.shininess
        );
        outln!(
            "     emission {}, reflectivity {}, transparency {}, ior {}, fresnel {}",
            v3(m.emission),
            v3(m.reflectivity),
            v3(m.transparency),
            m.ior,
            if m.fresnel { "on" } else { "off" }
        );
        if m.maps.is_some() {
            outln!("     {}", maps_summary(m));
        }
    }
    outln!("textures:   {}", scene.textures.len());
    for (i, t) in scene.textures.iter().enumerate() {
        outln!("  {i} {}: {}x{}", t.name, t.width, t.height);
    }
    if bounds.is_empty() {
        outln!("bounds:     empty");
    } else {
        outln!("bounds:     {} to {}", v3(bounds.min), v3(bounds.max));
    }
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

/// One line on what varies a material over its surface: "maps: base colour (set 0),
/// normal (scale 1); alpha 0.5, blend; single-sided".
fn maps_summary(m: &Material) -> String {
    let maps = &m.maps;
    let textures: Vec<String> = [
        ("base colour", maps.base_color),
        ("emissive", maps.emission),
        ("metallic-roughness", maps.metallic_roughness),
        ("occlusion", maps.occlusion),
        ("normal", maps.normal),
    ]
    .into_iter()
    .filter_map(|(name, t)| {
        Some(format!(
            "{name} (texture {}, set {})",
            t?.texture, t?.tex_coord
        ))
    })
    .collect();
    let mode = match maps.alpha_mode {
        AlphaMode::Opaque => "opaque".to_string(),
        AlphaMode::Mask { cutoff } => format!("mask below {cutoff}"),
        AlphaMode::Blend => "blend".to_string(),
    };
    format!(
        "maps: {}; alpha {}, {mode}; {}",
        if textures.is_empty() {
            "none".to_string()
        } else {
            textures.join(", ")
        },
        maps.alpha,
        if maps.double_sided {
            "double-sided"
        } else {
            "single-sided"
        }
    )
}
