//! Texture sampling: bilinear filtering and wrap modes against values worked out by
//! hand, a textured TOML scene, and the textured Duck.

use std::path::Path;

use crate::abi::{
    FILTER_LINEAR, FILTER_NEAREST, GpuTexture, TEXEL_LINEAR8, TEXEL_RGBE, TEXEL_SRGB8,
    WRAP_CLAMP_TO_EDGE, WRAP_MIRRORED_REPEAT, WRAP_REPEAT,
};
use crate::{RenderOptions, prepare};
use glam::{Vec2, Vec3};

/// A 2 × 2 linear texture: red, green on the top row; blue, white below.
fn checker(wrap: u32) -> (GpuTexture, Vec<u32>) {
    let texture = GpuTexture {
        first_texel: 0,
        width: 2,
        height: 2,
        wrap_s: wrap,
        wrap_t: wrap,
        encoding: TEXEL_LINEAR8,
        filter_mode: FILTER_LINEAR,
        _pad: 0,
    };
    let texels = vec![0xff00_00ff, 0xff00_ff00, 0xffff_0000, 0xffff_ffff];
    (texture, texels)
}

/// The RGB the CPU samples.
fn sample(texture: &GpuTexture, texels: &[u32], uv: Vec2) -> Vec3 {
    crate::cpu::texture::sample(texture, texels, uv).truncate()
}

#[test]
fn nearest_filtering_takes_the_texel_under_the_coordinate() {
    let (mut t, texels) = checker(WRAP_REPEAT);
    t.filter_mode = FILTER_NEAREST;
    assert_eq!(sample(&t, &texels, Vec2::new(0.49, 0.01)), Vec3::X);
    assert_eq!(sample(&t, &texels, Vec2::new(0.51, 0.01)), Vec3::Y);
    assert_eq!(sample(&t, &texels, Vec2::new(0.51, 0.99)), Vec3::ONE);
    assert_eq!(sample(&t, &texels, Vec2::new(1.01, 0.51)), Vec3::Z);
}

#[test]
fn texels_decode_as_their_encoding_says() {
    // sRGB 188 is linear 0.5029 (IEC 61966-2-1), and 10 is on the linear segment.
    let srgb = crate::cpu::texture::decode_texel(0x80_0a_00_bc, TEXEL_SRGB8);
    assert!((srgb.x - 0.502_886).abs() < 1e-5, "{srgb}");
    assert!((srgb.z - 10.0 / 255.0 / 12.92).abs() < 1e-7);
    assert!((srgb.w - 128.0 / 255.0).abs() < 1e-7, "alpha is linear");
    // RGBE: mantissa 128 with exponent byte 129 is (128 + 0.5) / 256 · 2 = 1.00390625.
    let rgbe = crate::cpu::texture::decode_texel(129 << 24 | 128, TEXEL_RGBE);
    assert_eq!(rgbe.x, 1.0 + 1.0 / 256.0);
    assert_eq!(
        (rgbe.y, rgbe.z, rgbe.w),
        (0.5 / 256.0 * 2.0, 0.5 / 256.0 * 2.0, 1.0)
    );
    for value in [0.001f32, 0.3, 1.0, 7.5, 1000.0] {
        let back =
            crate::cpu::texture::decode_texel(crate::scene::rgbe_encode([value; 3]), TEXEL_RGBE);
        assert!((back.x - value).abs() <= value / 128.0, "{value} -> {back}");
    }
}

fn close(a: Vec3, b: Vec3) -> bool {
    (a - b).abs().max_element() < 1e-6
}

#[test]
fn texel_centres_give_the_texel_and_midpoints_the_mean() {
    let (t, texels) = checker(WRAP_CLAMP_TO_EDGE);
    assert!(close(sample(&t, &texels, Vec2::new(0.25, 0.25)), Vec3::X));
    assert!(close(sample(&t, &texels, Vec2::new(0.75, 0.25)), Vec3::Y));
    assert!(close(sample(&t, &texels, Vec2::new(0.25, 0.75)), Vec3::Z));
    assert!(close(sample(&t, &texels, Vec2::new(0.75, 0.75)), Vec3::ONE));
    // Halfway between the four centres: their mean.
    assert!(close(
        sample(&t, &texels, Vec2::new(0.5, 0.5)),
        Vec3::new(0.5, 0.5, 0.5)
    ));
    // A quarter of the way from red to green.
    assert!(close(
        sample(&t, &texels, Vec2::new(0.375, 0.25)),
        Vec3::new(0.75, 0.25, 0.0)
    ));
}

#[test]
fn wrap_modes() {
    // Repeat: u = 0 lies between the last and first texel centres.
    let (t, texels) = checker(WRAP_REPEAT);
    assert!(close(
        sample(&t, &texels, Vec2::new(0.0, 0.25)),
        Vec3::new(0.5, 0.5, 0.0)
    ));
    assert!(close(
        sample(&t, &texels, Vec2::new(3.25, -1.75)),
        sample(&t, &texels, Vec2::new(0.25, 0.25))
    ));
    // Clamp: beyond the edge, the edge texel.
    let (t, texels) = checker(WRAP_CLAMP_TO_EDGE);
    assert!(close(sample(&t, &texels, Vec2::new(-5.0, 0.25)), Vec3::X));
    assert!(close(sample(&t, &texels, Vec2::new(0.0, 0.25)), Vec3::X));
    // Mirrored repeat: [1, 2) is [0, 1) backwards, so u = 1.25 looks like u = 0.75.
    let (t, texels) = checker(WRAP_MIRRORED_REPEAT);
    assert!(close(
        sample(&t, &texels, Vec2::new(1.25, 0.25)),
        sample(&t, &texels, Vec2::new(0.75, 0.25))
    ));
    assert!(close(sample(&t, &texels, Vec2::new(1.0, 0.25)), Vec3::Y));
}

#[test]
fn a_textured_toml_quad_shows_its_texels() {
    let dir = crate::test_support::scratch_dir("texture");
    // sRGB 255 and 0 decode to exactly 1 and 0.
    let png = image::RgbImage::from_fn(2, 2, |x, y| match (x, y) {
        (0, 0) => image::Rgb([255, 0, 0]),
        (1, 0) => image::Rgb([0, 255, 0]),
        (0, 1) => image::Rgb([0, 0, 255]),
        _ => image::Rgb([255, 255, 255]),
    });
    png.save(dir.join("checker.png")).unwrap();
    let text = r#"
        [camera]
        projection = "orthographic"
        half_height = 1.0
        eye = [0.0, 0.0, 5.0]
        width = 64
        height = 64
        [render]
        global_ambient = [1.0, 1.0, 1.0]
        shadows = false
        [[material]]
        name = "textured"
        ambient = [1.0, 1.0, 1.0]
        diffuse = [0.0, 0.0, 0.0]
        texture = "checker.png"
        [[mesh]]
        positions = [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]]
        indices = [[0, 1, 2], [0, 2, 3]]
        uvs = [[0, 1], [1, 1], [1, 0], [0, 0]]
        material = "textured"
    "#;
    let scene = crate::scene::toml::parse(text, Path::new("t.toml"), &dir).unwrap();
    let prepared = prepare(&scene, &RenderOptions::default()).unwrap();
    let (image, _) = crate::cpu::render(&prepared, &|_| {});
    // Pixels 16 and 47 sit 1/64 of a texel from the texel centres (u, v = 0.25, 0.75):
    // the image's top-left texel (red) at the top left, and so on: 1.6% of the next
    // texel blends in along each axis, 3% at most in all.
    let at = |x: u32, y: u32| image.pixel(x, y);
    let near = |a: Vec3, b: Vec3| (a - b).abs().max_element() < 0.04;
    assert!(near(at(16, 16), Vec3::X), "{}", at(16, 16));
    assert!(near(at(47, 16), Vec3::Y), "{}", at(47, 16));
    assert!(near(at(16, 47), Vec3::Z), "{}", at(16, 47));
    assert!(near(at(47, 47), Vec3::ONE), "{}", at(47, 47));
    let missing = crate::scene::toml::parse(
        &text.replace("checker.png", "nowhere.png"),
        Path::new("t.toml"),
        &dir,
    )
    .unwrap_err()
    .to_string();
    assert!(missing.contains("nowhere.png"), "{missing}");
}

#[test]
fn the_duck_is_textured() {
    let scene = crate::Scene::load(Path::new("tests/data/Duck/Duck.gltf")).unwrap();
    assert_eq!(scene.textures.len(), 1);
    assert_eq!(
        (scene.textures[0].width, scene.textures[0].height),
        (512, 512)
    );
    assert!(scene.warnings.is_empty(), "{:?}", scene.warnings);
    let material = &scene.materials[scene.meshes[0].material as usize];
    assert_eq!(material.maps.base_color.map(|t| t.texture), Some(0));
    // The texture is mostly yellow: its mean is far from grey.
    let t = &scene.textures[0];
    let mean: Vec3 = (0..512 * 512)
        .map(|k| t.texel(k % 512, k / 512).truncate())
        .sum::<Vec3>()
        / (512.0 * 512.0);
    assert!(
        mean.x > 0.3 && mean.y > 0.3 && mean.z < 0.1 * mean.x,
        "{mean}"
    );
}
