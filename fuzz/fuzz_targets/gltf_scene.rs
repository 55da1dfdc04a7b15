//! The glTF loader on arbitrary bytes (as a .gltf or .glb file): a scene or an error,
//! never a panic; an accepted scene must prepare and render (tiny) without panicking.
#![no_main]

use libfuzzer_sys::fuzz_target;
use specula::{RenderOptions, Scene, prepare};

fuzz_target!(|data: &[u8]| {
    let dir = std::env::temp_dir().join(format!("specula-fuzz-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let extension = if data.starts_with(b"glTF") {
        "glb"
    } else {
        "gltf"
    };
    let path = dir.join(format!("input.{extension}"));
    if std::fs::write(&path, data).is_err() {
        return;
    }
    let Ok(scene) = Scene::load(&path) else {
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
