//! glTF documents a few structured edits away from valid ones: loaded, and
//! what loads prepared and rendered (tiny) on the CPU, without a panic.
//!
//! The input and what is done with it live in ../common/gltf_structure.rs, which the corpus
//! replay in tests/it/fuzz_regressions.rs shares.
#![no_main]

#[path = "../common/gltf_structure.rs"]
mod gltf_structure;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = gltf_structure::run(data);
});
