//! The Rust structs of `src/layout.rs` against the GLSL structs of `shaders/common.glsl`,
//! as glslang laid them out: member names and offsets and array strides are read from the
//! SPIR-V of the layout kernel, which declares every scene struct in a storage buffer
//! (build.rs compiles it unoptimised, so every name is kept).

use std::collections::HashMap;
use std::mem::offset_of;

use specula::gpu::pipeline::{LAYOUT_SPV, TRACE_SPV};
use specula::layout::*;

const OP_NAME: u32 = 5;
const OP_MEMBER_NAME: u32 = 6;
const OP_TYPE_ARRAY: u32 = 28;
const OP_TYPE_RUNTIME_ARRAY: u32 = 29;
const OP_DECORATE: u32 = 71;
const OP_MEMBER_DECORATE: u32 = 72;
const DECORATION_ARRAY_STRIDE: u32 = 6;
const DECORATION_OFFSET: u32 = 35;

/// Per struct name: its members (name, offset) in order, and the stride of any array of it.
#[derive(Default, Debug)]
struct Reflected {
    members: Vec<(String, u32)>,
    array_stride: Option<u32>,
}

fn literal_string(words: &[u32]) -> String {
    let bytes: Vec<u8> = words.iter().flat_map(|w| w.to_le_bytes()).collect();
    let end = bytes.iter().position(|&b| b == 0).unwrap_or(bytes.len());
    String::from_utf8_lossy(&bytes[..end]).into_owned()
}

fn reflect() -> HashMap<String, Reflected> {
    let mut all = reflect_module(LAYOUT_SPV);
    all.extend(
        reflect_module(TRACE_SPV)
            .into_iter()
            .filter(|(n, _)| n.starts_with("GpuRay")),
    );
    all
}

fn reflect_module(spv: &[u8]) -> HashMap<String, Reflected> {
    let words: Vec<u32> = spv
        .chunks_exact(4)
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    assert_eq!(words[0], 0x0723_0203, "not SPIR-V");
    let mut names: HashMap<u32, String> = HashMap::new();
    let mut member_names: HashMap<(u32, u32), String> = HashMap::new();
    let mut offsets: HashMap<u32, Vec<(u32, u32)>> = HashMap::new();
    let mut strides: HashMap<u32, u32> = HashMap::new();
    let mut array_of: Vec<(u32, u32)> = Vec::new();
    let mut i = 5;
    while i < words.len() {
        let count = (words[i] >> 16) as usize;
        let opcode = words[i] & 0xffff;
        let operands = &words[i + 1..i + count];
        match opcode {
            OP_NAME => {
                names.insert(operands[0], literal_string(&operands[1..]));
            }
            OP_MEMBER_NAME => {
                member_names.insert((operands[0], operands[1]), literal_string(&operands[2..]));
            }
            OP_MEMBER_DECORATE if operands[2] == DECORATION_OFFSET => {
                offsets
                    .entry(operands[0])
                    .or_default()
                    .push((operands[1], operands[3]));
            }
            OP_DECORATE if operands[1] == DECORATION_ARRAY_STRIDE => {
                strides.insert(operands[0], operands[2]);
            }
            OP_TYPE_ARRAY | OP_TYPE_RUNTIME_ARRAY => array_of.push((operands[0], operands[1])),
            _ => {}
        }
        assert!(count > 0, "malformed SPIR-V");
        i += count;
    }
    let mut out: HashMap<String, Reflected> = HashMap::new();
    for (id, mut members) in offsets {
        members.sort();
        let Some(name) = names.get(&id) else { continue };
        let entry = out.entry(name.clone()).or_default();
        entry.members = members
            .iter()
            .map(|(m, offset)| {
                (
                    member_names.get(&(id, *m)).cloned().unwrap_or_default(),
                    *offset,
                )
            })
            .collect();
        if let Some((array, _)) = array_of.iter().find(|(_, element)| *element == id) {
            entry.array_stride = strides.get(array).copied().or(entry.array_stride);
        }
    }
    out
}

/// Asserts that GLSL struct `glsl` has exactly the non-padding members of `rust`, at the
/// same offsets, and (when arrays of it exist) the Rust size as its array stride.
fn check(reflected: &HashMap<String, Reflected>, glsl: &str, size: usize, rust: &[(&str, usize)]) {
    let r = reflected.get(glsl).unwrap_or_else(|| {
        panic!(
            "{glsl} not found in the SPIR-V; found {:?}",
            reflected.keys()
        )
    });
    let glsl_members: Vec<(&str, u32)> = r
        .members
        .iter()
        .filter(|(n, _)| !n.starts_with('_'))
        .map(|(n, o)| (n.as_str(), *o))
        .collect();
    let rust_members: Vec<(&str, u32)> = rust
        .iter()
        .filter(|(n, _)| !n.starts_with('_'))
        .map(|(n, o)| (*n, *o as u32))
        .collect();
    assert_eq!(
        glsl_members, rust_members,
        "{glsl}: members and offsets differ"
    );
    if let Some(stride) = r.array_stride {
        assert_eq!(
            stride as usize, size,
            "{glsl}: array stride differs from the Rust size"
        );
    }
    let last_glsl = r.members.last().map_or(0, |(_, o)| *o as usize);
    assert!(
        last_glsl < size,
        "{glsl}: a GLSL member lies beyond the Rust struct's size"
    );
}

macro_rules! fields {
    ($t:ty: $($f:ident),* $(,)?) => {
        (size_of::<$t>(), vec![$((stringify!($f), offset_of!($t, $f))),*])
    };
}

#[test]
fn rust_and_glsl_layouts_agree() {
    let reflected = reflect();
    let cases = [
        (
            "GpuWideNode",
            fields!(GpuWideNode: p, e_imask, child_base, primitive_base, meta, min_x, max_x,
                min_y, max_y, min_z, max_z),
        ),
        (
            "GpuTriangle",
            fields!(GpuTriangle: v0, scene_index, v1, material, v2, shading),
        ),
        ("GpuTriangleIndices", fields!(GpuTriangleIndices: vertices)),
        ("GpuVertex", fields!(GpuVertex: position, u, normal, v)),
        (
            "GpuMaterial",
            fields!(GpuMaterial: ambient, shininess, diffuse, ior, specular, fresnel, emission,
                texture, reflectivity, transparency),
        ),
        (
            "GpuLight",
            fields!(GpuLight: position, kind, ambient, constant_attenuation, diffuse,
                linear_attenuation, specular, quadratic_attenuation, spot_direction,
                spot_cos_cutoff, spot_exponent, range, cone_scale, cone_offset,
                spot_cutoff_is_180, area_u, samples, area_v, radius),
        ),
        ("GpuSphere", fields!(GpuSphere: center, radius, material)),
        ("GpuPlane", fields!(GpuPlane: normal, d, material)),
        (
            "GpuTexture",
            fields!(GpuTexture: first_texel, width, height, wrap_s, wrap_t),
        ),
        (
            "FrameBlock",
            fields!(GpuFrame: eye, projection, forward, width, right, height, up, spp,
                global_ambient, shadows, background, specular_model, light_count,
                sphere_count, plane_count, node_count, vertex_count, max_depth,
                transparent_shadows, bvh_min, bvh_max),
        ),
        ("AnalyticBlock", fields!(GpuAnalytic: spheres, planes)),
        ("GpuRay", fields!(GpuRay: origin, t_max, direction)),
        ("GpuRayHit", fields!(GpuRayHit: t, kind, index, walk)),
        (
            "TileBlock",
            fields!(GpuTile: origin_x, origin_y, width, height, output_first_pixel, aov, group_stride),
        ),
    ];
    for (glsl, (size, members)) in &cases {
        check(&reflected, glsl, *size, members);
    }
}

#[test]
fn reflection_sees_a_deliberate_mismatch() {
    // The oracle itself: a wrong offset table must be caught.
    let reflected = reflect();
    let result = std::panic::catch_unwind(|| {
        check(
            &reflected,
            "GpuSphere",
            32,
            &[("center", 0), ("radius", 16), ("material", 12)],
        );
    });
    assert!(result.is_err());
}

/// The GPU's wide tree keeps every triangle in the boxes above it: each child box, decoded
/// as the kernels decode it, holds every vertex of every triangle below it (brute force
/// over the subtree), and the leaves refer to every triangle slot exactly once.
#[test]
fn wide_nodes_hold_their_triangles() {
    for path in [
        "tests/data/Duck/Duck.gltf",
        "tests/data/FlightHelmet/FlightHelmet.gltf",
    ] {
        let scene = specula::scene::Scene::load(std::path::Path::new(path)).unwrap();
        let prepared = specula::prepare(&scene, &specula::RenderOptions::default()).unwrap();
        let nodes = &prepared.wide_nodes;
        let triangles = prepared.gpu_triangles();
        let mut seen = vec![0u32; triangles.len()];
        // The triangle slots below node `index`, each counted in `seen` once.
        fn slots_below(nodes: &[GpuWideNode], index: u32, seen: &mut [u32]) -> Vec<u32> {
            let n = &nodes[index as usize];
            let mut out = Vec::new();
            for c in 0..8 {
                out.extend(child_slots(nodes, n, c, seen));
            }
            out
        }
        fn child_slots(
            nodes: &[GpuWideNode],
            n: &GpuWideNode,
            c: usize,
            seen: &mut [u32],
        ) -> Vec<u32> {
            let meta = n.meta[c] as u32;
            if meta == 0 {
                return Vec::new();
            }
            if meta & 0b1_1000 == 0b1_1000 {
                let slot = meta & 0b111;
                let below = (n.e_imask[3] as u32 & ((1 << slot) - 1)).count_ones();
                return slots_below(nodes, n.child_base + below, seen);
            }
            let first = n.primitive_base + (meta & 0b1_1111);
            let count = (meta >> 5).count_ones();
            (first..first + count)
                .inspect(|&s| seen[s as usize] += 1)
                .collect()
        }
        for (index, n) in nodes.iter().enumerate() {
            let cell: [f32; 3] =
                std::array::from_fn(|a| f32::from_bits((n.e_imask[a] as u32) << 23));
            for c in 0..8 {
                if n.meta[c] == 0 {
                    continue;
                }
                let lo = [n.min_x[c], n.min_y[c], n.min_z[c]];
                let hi = [n.max_x[c], n.max_y[c], n.max_z[c]];
                let mut scratch = vec![0u32; triangles.len()];
                for slot in child_slots(nodes, n, c, &mut scratch) {
                    let t = &triangles[slot as usize];
                    for v in [t.v0, t.v1, t.v2] {
                        for a in 0..3 {
                            let (min, max) = (
                                lo[a] as f32 * cell[a] + n.p[a],
                                hi[a] as f32 * cell[a] + n.p[a],
                            );
                            assert!(
                                min <= v[a] && v[a] <= max,
                                "{path} node {index} child {c} axis {a}: {} outside [{min}, {max}]",
                                v[a]
                            );
                        }
                    }
                }
            }
        }
        slots_below(nodes, 0, &mut seen);
        assert!(
            seen.iter().all(|&k| k == 1),
            "{path}: a triangle slot is reached {} times",
            seen.iter().find(|&&k| k != 1).unwrap()
        );
        let mut scene_order: Vec<u32> = triangles.iter().map(|t| t.scene_index).collect();
        scene_order.sort_unstable();
        assert!(
            scene_order
                .iter()
                .copied()
                .eq(0..prepared.triangle_indices.len() as u32),
            "{path}: the wide tree's triangles are not the scene's, once each"
        );
    }
}
