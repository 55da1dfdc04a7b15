//! Pieces of a frame, PNGs of any kind carrying any `specula` record, read and
//! merged: an error or a merged frame, never a panic or an abort.
//!
//! The input and what is done with it live in ../common/merge_record.rs, which the corpus
//! replay in tests/it/fuzz_regressions.rs shares.
#![no_main]

#[path = "../common/merge_record.rs"]
mod merge_record;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = merge_record::run(data);
});
