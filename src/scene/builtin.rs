//! The built-in default scene, shipped as TOML so that `specula scene default` can print it
//! for users to edit.

use std::path::Path;

use super::Scene;
use crate::error::Error;

/// The default scene's source text.
pub const DEFAULT_SCENE_TOML: &str = include_str!("default.toml");

/// The default scene: three tessellated spheres in flat, Gouraud and Phong shading, an
/// analytic sphere, a plane receiving hard shadows, and a point, a spot and a directional
/// light, each coloured.
pub fn default_scene() -> Result<Scene, Error> {
    super::toml::parse(
        DEFAULT_SCENE_TOML,
        Path::new("<default scene>"),
        Path::new("."),
    )
}
