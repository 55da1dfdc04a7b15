//! Any render options on the default scene and tiny TOML ones: prepared (and
//! rendered when small) or refused, never a panic or an abort.
//!
//! The input and what is done with it live in ../common/render_options.rs, which the corpus
//! replay in tests/it/fuzz_regressions.rs shares.
#![no_main]

#[path = "../common/render_options.rs"]
mod render_options;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = render_options::run(data);
});
