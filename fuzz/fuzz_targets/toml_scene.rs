//! The TOML loader on arbitrary text: it must return a scene or an error, never panic,
//! and a scene it accepts must prepare and render (tiny) without panicking.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use specula::{RenderOptions, prepare};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(scene) =
        specula::scene::toml::parse(text, Path::new("fuzz.toml"), Path::new("/nonexistent"))
    else {
        return;
    };
    let options = RenderOptions {
        width: Some(4),
        height: Some(3),
        ..RenderOptions::default()
    };
    if let Ok(prepared) = prepare(&scene, &options) {
        let _ = specula::Engine::Cpu { fallback: None }.render(&prepared, &|_| {});
    }
});
