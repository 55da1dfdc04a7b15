//! Texture sampling with glTF's wrap modes and filters, done by hand so that both backends
//! decode and filter identically (lavapipe has no descriptor indexing, so the GPU keeps
//! every texture's texels in one texel buffer). Mirrors `shaders/texture.glsl`.

use glam::{Vec2, Vec3, Vec4};

use crate::abi::{
    FILTER_NEAREST, GpuTexture, GpuTextureSlot, TEXEL_LINEAR8, TEXEL_RGBE, WRAP_CLAMP_TO_EDGE,
    WRAP_MIRRORED_REPEAT,
};
use crate::scene::{TexelEncoding, decode_texel as decode_scene_texel};

/// Brings a coordinate into one period of its wrap mode: `[0, 1)` for repeat, `[0, 2)`
/// for mirrored repeat, `[0, 1]` for clamp. Done before scaling, so that texel indices
/// stay small whatever the UV.
fn wrap_coordinate(c: f32, mode: u32) -> f32 {
    if mode == WRAP_CLAMP_TO_EDGE {
        c.clamp(0.0, 1.0)
    } else if mode == WRAP_MIRRORED_REPEAT {
        c - 2.0 * (0.5 * c).floor()
    } else {
        c - c.floor()
    }
}

/// A texel index one step outside `[0, n)` at most (or within `[-1, 2n]` for mirrored
/// repeat) brought into `[0, n)`.
fn wrap_index(i: i32, n: i32, mode: u32) -> i32 {
    if mode == WRAP_CLAMP_TO_EDGE {
        i.clamp(0, n - 1)
    } else if mode == WRAP_MIRRORED_REPEAT {
        let period = 2 * n;
        let k = if i < 0 {
            i + period
        } else if i >= period {
            i - period
        } else {
            i
        };
        if k < n { k } else { period - 1 - k }
    } else if i < 0 {
        i + n
    } else if i >= n {
        i - n
    } else {
        i
    }
}

/// One texel word as linear RGBA in the texture's `TEXEL_*` encoding.
pub fn decode_texel(word: u32, encoding: u32) -> Vec4 {
    let encoding = if encoding == TEXEL_LINEAR8 {
        TexelEncoding::Linear8
    } else if encoding == TEXEL_RGBE {
        TexelEncoding::Rgbe
    } else {
        TexelEncoding::Srgb8
    };
    decode_scene_texel(word, encoding)
}

/// Texel `(i, j)` of a texture whose texels are `texels` (the GPU finds them at
/// `first_texel` in one buffer of all textures).
fn texel_at(texture: &GpuTexture, texels: &[u32], i: i32, j: i32) -> Vec4 {
    let w = texture.width as i32;
    let i = wrap_index(i, w, texture.wrap_s);
    let j = wrap_index(j, texture.height as i32, texture.wrap_t);
    decode_texel(texels[(j * w + i) as usize], texture.encoding)
}

/// The linear RGBA at `uv` of the texture whose texels are `texels`: the texel under it (nearest), or bilinearly
/// filtered between the four nearest texel centres (texel `(i, j)` has its centre at
/// `((i + 0.5) / width, (j + 0.5) / height)`), each texel decoded before filtering.
pub fn sample(texture: &GpuTexture, texels: &[u32], uv: Vec2) -> Vec4 {
    let x = wrap_coordinate(uv.x, texture.wrap_s) * texture.width as f32;
    let y = wrap_coordinate(uv.y, texture.wrap_t) * texture.height as f32;
    // x and y lie in [-0.5, 2·side]: above −1, where truncating `c + 1` and taking 1 away
    // is `floor(c)`, without the library call `f32::floor` is on x86-64's baseline.
    let floor = |c: f32| ((c + 1.0) as i32 - 1) as f32;
    if texture.filter_mode == FILTER_NEAREST {
        return texel_at(texture, texels, floor(x) as i32, floor(y) as i32);
    }
    let x = x - 0.5;
    let y = y - 0.5;
    let x0 = floor(x);
    let y0 = floor(y);
    let fx = x - x0;
    let fy = y - y0;
    let (x0, y0) = (x0 as i32, y0 as i32);
    // The footprint's two columns and two rows, each wrapped once.
    let (w, h) = (texture.width as i32, texture.height as i32);
    let (i0, i1) = (
        wrap_index(x0, w, texture.wrap_s),
        wrap_index(x0 + 1, w, texture.wrap_s),
    );
    let (j0, j1) = (
        wrap_index(y0, h, texture.wrap_t) * w,
        wrap_index(y0 + 1, h, texture.wrap_t) * w,
    );
    let texel = |k: i32| decode_texel(texels[k as usize], texture.encoding);
    let top = texel(j0 + i0) * (1.0 - fx) + texel(j0 + i1) * fx;
    let bottom = texel(j1 + i0) * (1.0 - fx) + texel(j1 + i1) * fx;
    top * (1.0 - fy) + bottom * fy
}

/// The coordinates a texture slot reads at: its coordinate set, moved by its transform.
pub fn slot_uv(slot: &GpuTextureSlot, uv0: Vec2, uv1: Vec2) -> Vec2 {
    let uv = if slot.tex_coord == 1 { uv1 } else { uv0 };
    let h = uv.extend(1.0);
    Vec2::new(Vec3::from(slot.row_u).dot(h), Vec3::from(slot.row_v).dot(h))
}

/// Where an equirectangular image is read for the unit direction `d`, turned by
/// `-rotation` about +Y (`sin`, `cos`): the image's centre column looks along −Z, `u`
/// grows toward +X, `v = 0` is straight up.
pub fn environment_uv(d: Vec3, sin: f32, cos: f32) -> Vec2 {
    let x = cos * d.x + sin * d.z;
    let z = -sin * d.x + cos * d.z;
    let u = 0.5 + x.atan2(-z) * (0.5 / std::f32::consts::PI);
    let v = d.y.clamp(-1.0, 1.0).acos() * (1.0 / std::f32::consts::PI);
    Vec2::new(u, v)
}
