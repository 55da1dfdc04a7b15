//! The Rust layouts of `src/abi` against the GLSL that build.rs generates from them, as
//! glslang laid it out: member names, offsets and array strides read from the kernels'
//! SPIR-V (compiled unoptimised, so every name is kept). The generator writes each field
//! in the Rust order, but std430 and std140 place them by their own rules, which a
//! careless field (a `vec3` not followed by a scalar, an array in a uniform block) breaks.

use std::collections::HashMap;

use super::{GpuAnalytic, GpuFrame, GpuStruct, KERNELS, Kernel, STRUCTS, StructLayout};
use crate::gpu::{TexelBuffers, spirv};

const OP_NAME: u32 = 5;
const OP_MEMBER_NAME: u32 = 6;
const OP_TYPE_ARRAY: u32 = 28;
const OP_TYPE_RUNTIME_ARRAY: u32 = 29;
const OP_DECORATE: u32 = 71;
const OP_MEMBER_DECORATE: u32 = 72;
const DECORATION_ARRAY_STRIDE: u32 = 6;
const DECORATION_OFFSET: u32 = 35;

/// Per struct or block name: its members (name, offset) in order, and the stride of any
/// array of it.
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

/// Every laid-out struct and block of every kernel.
fn reflect() -> HashMap<String, Reflected> {
    let mut all = HashMap::new();
    for kernel in &KERNELS {
        all.extend(reflect_module(spirv(kernel.kernel, TexelBuffers::Storage)));
    }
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
        assert!(count > 0, "malformed SPIR-V");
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
                let name = member_names.get(&(id, *m)).cloned().unwrap_or_default();
                (name, *offset)
            })
            .collect();
        if let Some((array, _)) = array_of.iter().find(|(_, element)| *element == id) {
            entry.array_stride = strides.get(array).copied().or(entry.array_stride);
        }
    }
    out
}

/// Asserts that the GLSL struct or block `glsl` has exactly the non-padding fields of
/// `rust`, at the same offsets, and (where arrays of it exist) the Rust size as its
/// array stride.
fn check(reflected: &HashMap<String, Reflected>, glsl: &str, rust: &StructLayout) {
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
        .fields
        .iter()
        .filter(|f| !f.name.starts_with('_'))
        .map(|f| (f.name, f.offset as u32))
        .collect();
    assert_eq!(
        glsl_members, rust_members,
        "{glsl}: members and offsets differ"
    );
    if let Some(stride) = r.array_stride {
        assert_eq!(
            stride as usize, rust.size,
            "{glsl}: array stride differs from the Rust size"
        );
    }
    let last_glsl = r.members.last().map_or(0, |(_, o)| *o as usize);
    assert!(
        last_glsl < rust.size,
        "{glsl}: a GLSL member lies beyond the Rust struct's size"
    );
}

#[test]
fn rust_and_glsl_layouts_agree() {
    let reflected = reflect();
    for layout in STRUCTS {
        check(&reflected, layout.name, layout);
    }
    check(&reflected, "FrameBlock", &GpuFrame::LAYOUT);
    check(&reflected, "AnalyticBlock", &GpuAnalytic::LAYOUT);
    for kernel in &KERNELS {
        check(
            &reflected,
            &format!("{}Block", kernel.push.name),
            &kernel.push,
        );
    }
    // Every kernel has its own push constants, and the layout kernel copies every
    // struct, so every struct and block above was found.
    assert!(KERNELS.iter().any(|k| k.kernel == Kernel::Layout));
}

#[test]
fn reflection_sees_a_deliberate_mismatch() {
    // The oracle itself: a wrong offset table must be caught.
    let reflected = reflect();
    let mut fields = super::GpuSphere::LAYOUT.fields.to_vec();
    fields.swap(1, 2);
    let wrong = StructLayout {
        fields: fields.leak(),
        ..super::GpuSphere::LAYOUT
    };
    let result = std::panic::catch_unwind(|| check(&reflected, "GpuSphere", &wrong));
    assert!(result.is_err());
}
