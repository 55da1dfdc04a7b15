//! The scene's lights, materials, textures and camera as the structs both backends read.

use crate::abi::*;
use crate::bvh;
use crate::scene::{
    AlphaMode, AreaShape, Filter, LightKind, Projection, Scene, ShadingMode, SpecularModel,
    TexelEncoding, TextureRef, Wrap,
};

/// The materials, and the maps and texture slots of those that have any.
pub(super) fn gpu_materials(
    scene: &Scene,
) -> (Vec<GpuMaterial>, Vec<GpuMaterialMaps>, Vec<GpuTextureSlot>) {
    let mut all_maps = Vec::new();
    let mut slots = Vec::new();
    let slot = |t: Option<TextureRef>| match t {
        None => GpuTextureSlot {
            texture: NO_TEXTURE,
            ..GpuTextureSlot::default()
        },
        Some(t) => {
            let [row_u, row_v] = t.transform.rows();
            GpuTextureSlot {
                row_u,
                texture: t.texture,
                row_v,
                tex_coord: t.tex_coord,
            }
        }
    };
    let materials = scene
        .materials
        .iter()
        .map(|m| {
            let maps = &m.maps;
            let index = if maps.is_some() {
                let first_slot = slots.len() as u32;
                slots.extend(
                    [
                        maps.base_color,
                        maps.emission,
                        maps.metallic_roughness,
                        maps.occlusion,
                        maps.normal,
                    ]
                    .map(slot),
                );
                let pbr = maps.pbr.unwrap_or(crate::scene::Pbr {
                    base_color: glam::Vec3::ONE,
                    metallic: 0.0,
                    roughness: 1.0,
                    transmission: 0.0,
                });
                all_maps.push(GpuMaterialMaps {
                    base_color: pbr.base_color.into(),
                    alpha: maps.alpha,
                    metallic: pbr.metallic,
                    roughness: pbr.roughness,
                    transmission: pbr.transmission,
                    pbr: maps.pbr.is_some() as u32,
                    occlusion_strength: maps.occlusion_strength,
                    normal_scale: maps.normal_scale,
                    alpha_cutoff: match maps.alpha_mode {
                        AlphaMode::Mask { cutoff } => cutoff,
                        _ => 0.0,
                    },
                    first_slot,
                });
                all_maps.len() as u32 - 1
            } else {
                NO_MAPS
            };
            GpuMaterial {
                ambient: m.ambient.into(),
                shininess: m.shininess,
                diffuse: m.diffuse.into(),
                ior: m.ior,
                specular: m.specular.into(),
                fresnel: m.fresnel as u32,
                emission: m.emission.into(),
                maps: index,
                reflectivity: m.reflectivity.into(),
                alpha_mode: match maps.alpha_mode {
                    AlphaMode::Opaque => ALPHA_OPAQUE,
                    AlphaMode::Mask { .. } => ALPHA_MASK,
                    AlphaMode::Blend => ALPHA_BLEND,
                },
                transparency: m.transparency.into(),
                double_sided: maps.double_sided as u32,
            }
        })
        .collect();
    (materials, all_maps, slots)
}

pub(super) fn gpu_textures(scene: &Scene) -> Vec<GpuTexture> {
    let wrap = |w: Wrap| match w {
        Wrap::Repeat => WRAP_REPEAT,
        Wrap::ClampToEdge => WRAP_CLAMP_TO_EDGE,
        Wrap::MirroredRepeat => WRAP_MIRRORED_REPEAT,
    };
    let mut first_texel = 0;
    scene
        .textures
        .iter()
        .map(|t| {
            let g = GpuTexture {
                first_texel,
                width: t.width,
                height: t.height,
                wrap_s: wrap(t.wrap_s),
                wrap_t: wrap(t.wrap_t),
                encoding: match t.encoding {
                    TexelEncoding::Srgb8 => TEXEL_SRGB8,
                    TexelEncoding::Linear8 => TEXEL_LINEAR8,
                    TexelEncoding::Rgbe => TEXEL_RGBE,
                },
                filter_mode: match t.filter {
                    Filter::Nearest => FILTER_NEAREST,
                    Filter::Linear => FILTER_LINEAR,
                },
                _pad: 0,
            };
            first_texel += t.width * t.height;
            g
        })
        .collect()
}

pub(super) fn shading_constant(mode: ShadingMode) -> u32 {
    match mode {
        ShadingMode::Flat => SHADING_FLAT,
        ShadingMode::Gouraud => SHADING_GOURAUD,
        ShadingMode::Phong => SHADING_PHONG,
    }
}

pub(super) fn frame(
    scene: &Scene,
    width: u32,
    height: u32,
    spp: u32,
    bvh: &bvh::FlatBvh,
    vertex_count: usize,
) -> GpuFrame {
    let c = &scene.camera;
    let forward = (c.target - c.eye).normalize();
    let right = forward.cross(c.up).normalize();
    let up = right.cross(forward);
    let aspect = width as f32 / height as f32;
    let (projection, half_height) = match c.projection {
        Projection::Perspective { fov_y_deg } => {
            (PROJECTION_PERSPECTIVE, (0.5 * fov_y_deg.to_radians()).tan())
        }
        Projection::Orthographic { half_height } => (PROJECTION_ORTHOGRAPHIC, half_height),
    };
    let r = &scene.render;
    let root = bvh.nodes.first().copied().unwrap_or_default();
    GpuFrame {
        eye: c.eye.into(),
        projection,
        forward: forward.into(),
        width,
        right: (right * half_height * aspect).into(),
        height,
        up: (up * half_height).into(),
        spp,
        global_ambient: r.global_ambient.into(),
        shadows: r.shadows as u32,
        background: r.background.into(),
        specular_model: match r.specular_model {
            SpecularModel::Phong => SPECULAR_PHONG,
            SpecularModel::Blinn => SPECULAR_BLINN,
        },
        light_count: scene.lights.len() as u32,
        sphere_count: scene.spheres.len() as u32,
        plane_count: scene.planes.len() as u32,
        node_count: bvh.nodes.len() as u32,
        vertex_count: vertex_count as u32,
        max_depth: 0,
        transparent_shadows: 0,
        local_viewer: r.local_viewer as u32,
        bvh_min: root.aabb_min,
        two_side: r.two_side as u32,
        bvh_max: root.aabb_max,
        environment: r.environment.map_or(NO_TEXTURE, |e| e.texture),
        environment_intensity: r.environment.map_or(0.0, |e| e.intensity),
        environment_sin: r
            .environment
            .map_or(0.0, |e| e.rotation_deg.to_radians().sin()),
        environment_cos: r
            .environment
            .map_or(1.0, |e| e.rotation_deg.to_radians().cos()),
        near: c.near,
        far: c.far,
        vertex_attributes: 0,
        see_through: 0,
        _pad: 0,
    }
}

/// For each triangle slot of the wide tree, a slot of the binary tree's leaves holding the
/// same input triangle (with spatial splits a triangle fills several of each).
pub(super) fn wide_slots(bvh: &bvh::FlatBvh) -> Vec<u32> {
    let inputs = bvh
        .primitive_order
        .iter()
        .copied()
        .max()
        .map_or(0, |m| m as usize + 1);
    let mut slot_of_input = vec![u32::MAX; inputs];
    for (slot, &input) in bvh.primitive_order.iter().enumerate() {
        slot_of_input[input as usize] = slot as u32;
    }
    bvh.wide
        .primitive_order
        .iter()
        .map(|&input| slot_of_input[input as usize])
        .collect()
}

pub(super) fn gpu_light(light: &crate::scene::Light) -> GpuLight {
    let mut g = GpuLight {
        ambient: light.ambient.into(),
        diffuse: light.diffuse.into(),
        specular: light.specular.into(),
        constant_attenuation: 1.0,
        spot_cutoff_is_180: 1,
        spot_direction: [0.0, 0.0, -1.0],
        spot_cos_cutoff: -1.0,
        samples: 1,
        ..GpuLight::default()
    };
    match light.kind {
        LightKind::Directional { direction } => {
            g.kind = LIGHT_GL_DIRECTIONAL;
            g.position = direction.normalize().into();
        }
        LightKind::Positional {
            position,
            spot,
            constant_attenuation,
            linear_attenuation,
            quadratic_attenuation,
        } => {
            g.kind = LIGHT_GL_POSITIONAL;
            g.position = position.into();
            g.constant_attenuation = constant_attenuation;
            g.linear_attenuation = linear_attenuation;
            g.quadratic_attenuation = quadratic_attenuation;
            g.spot_cutoff_is_180 = (spot.cutoff_deg == 180.0) as u32;
            g.spot_direction = spot.direction.normalize_or_zero().into();
            g.spot_cos_cutoff = spot.cutoff_deg.to_radians().cos();
            g.spot_exponent = spot.exponent;
        }
        LightKind::Area {
            shape,
            samples,
            constant_attenuation,
            linear_attenuation,
            quadratic_attenuation,
        } => {
            g.samples = samples;
            g.constant_attenuation = constant_attenuation;
            g.linear_attenuation = linear_attenuation;
            g.quadratic_attenuation = quadratic_attenuation;
            match shape {
                AreaShape::Rect {
                    corner,
                    edge_u,
                    edge_v,
                } => {
                    g.kind = LIGHT_AREA_RECT;
                    g.position = corner.into();
                    g.area_u = edge_u.into();
                    g.area_v = edge_v.into();
                }
                AreaShape::Sphere { center, radius } => {
                    g.kind = LIGHT_AREA_SPHERE;
                    g.position = center.into();
                    g.radius = radius;
                }
            }
        }
        LightKind::GltfPoint { position, range } => {
            g.kind = LIGHT_GLTF_POINT;
            g.position = position.into();
            g.range = range.unwrap_or(0.0);
        }
        LightKind::GltfSpot {
            position,
            direction,
            inner_cone_angle,
            outer_cone_angle,
            range,
        } => {
            g.kind = LIGHT_GLTF_SPOT;
            g.position = position.into();
            g.range = range.unwrap_or(0.0);
            g.spot_direction = direction.normalize_or_zero().into();
            // KHR_lights_punctual's reference: lightAngleScale and lightAngleOffset.
            let cos_outer = outer_cone_angle.cos();
            let scale = 1.0 / (inner_cone_angle.cos() - cos_outer).max(0.001);
            g.cone_scale = scale;
            g.cone_offset = -cos_outer * scale;
        }
    }
    g
}
