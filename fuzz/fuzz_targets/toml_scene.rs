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
    // An empty folder of this process's own: the parser resolves the folder (a missing
    // one fails every input), and the files a scene names are not there.
    let base = std::env::temp_dir().join(format!("specula-fuzz-toml-{}", std::process::id()));
    if std::fs::create_dir_all(&base).is_err() {
        return;
    }
    let Ok(scene) = specula::scene::toml::parse(text, Path::new("fuzz.toml"), &base) else {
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
