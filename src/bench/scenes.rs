//! The scenes `specula bench` measures when none is named: the built-in scene and the
//! sample models of `tests/data`, embedded in the binary, so that an installed `specula`
//! measures the same scenes from any folder.

use std::path::PathBuf;

use crate::error::Error;

/// One sample model: its folder under `tests/data`, the scene file, and every file it
/// reads (its licence travels with it).
struct Model {
    folder: &'static str,
    scene: &'static str,
    files: &'static [(&'static str, &'static [u8])],
}

macro_rules! model {
    ($folder:literal, $scene:literal, [$($file:literal),* $(,)?]) => {
        Model {
            folder: $folder,
            scene: $scene,
            files: &[$((
                $file,
                include_bytes!(concat!("../../tests/data/", $folder, "/", $file)) as &[u8],
            )),*],
        }
    };
}

const MODELS: &[Model] = &[
    model!("Box", "Box.gltf", ["Box.gltf", "Box0.bin", "LICENSE.md"]),
    model!(
        "Duck",
        "Duck.gltf",
        ["Duck.gltf", "Duck0.bin", "DuckCM.png", "LICENSE.md"]
    ),
    model!(
        "Lights",
        "LightsSpot.gltf",
        ["LightsSpot.gltf", "LightsSpot.bin", "LICENSE.md"]
    ),
    model!(
        "FlightHelmet",
        "FlightHelmet.gltf",
        ["FlightHelmet.gltf", "FlightHelmet.bin", "LICENSE.md"]
    ),
    model!(
        "MetalRoughSpheresNoTextures",
        "MetalRoughSpheresNoTextures.gltf",
        [
            "MetalRoughSpheresNoTextures.gltf",
            "MetalRoughSpheresNoTextures.bin",
            "LICENSE.md"
        ]
    ),
];

/// The standard scenes, written out to a temporary folder that lives as long as this.
pub struct StandardScenes {
    _folder: tempfile::TempDir,
    /// Each scene's name in the bench's rows (`default`, or its path in the sources, the
    /// same on every machine so that `--compare` matches rows) and the file to load
    /// (`default` for the built-in scene).
    pub scenes: Vec<(String, PathBuf)>,
}

/// The built-in scene and the embedded sample models, written to a temporary folder.
pub fn standard_scenes() -> Result<StandardScenes, Error> {
    let folder = tempfile::Builder::new()
        .prefix("specula-bench-")
        .tempdir()
        .map_err(|e| Error::io(&std::env::temp_dir(), e))?;
    let mut scenes = vec![("default".to_string(), PathBuf::from("default"))];
    for model in MODELS {
        let dir = folder.path().join(model.folder);
        std::fs::create_dir(&dir).map_err(|e| Error::io(&dir, e))?;
        for (name, bytes) in model.files {
            let path = dir.join(name);
            std::fs::write(&path, bytes).map_err(|e| Error::io(&path, e))?;
        }
        scenes.push((
            format!("tests/data/{}/{}", model.folder, model.scene),
            dir.join(model.scene),
        ));
    }
    Ok(StandardScenes {
        _folder: folder,
        scenes,
    })
}
