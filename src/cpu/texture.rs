//! Bilinear texture sampling with glTF's wrap modes, done by hand so that both backends
//! filter identically (lavapipe has no descriptor indexing, so the GPU keeps every
//! texture's texels in one texel buffer). Mirrors `shaders/texture.glsl`.

use glam::{Vec2, Vec3};

use crate::abi::{GpuTexture, WRAP_CLAMP_TO_EDGE, WRAP_MIRRORED_REPEAT};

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

/// The texture's colour at `uv`, bilinearly filtered between the four nearest texel
/// centres (texel `(i, j)` has its centre at `((i + 0.5) / width, (j + 0.5) / height)`).
pub fn sample(texture: &GpuTexture, texels: &[[f32; 4]], uv: Vec2) -> Vec3 {
    let w = texture.width as i32;
    let h = texture.height as i32;
    let x = wrap_coordinate(uv.x, texture.wrap_s) * texture.width as f32 - 0.5;
    let y = wrap_coordinate(uv.y, texture.wrap_t) * texture.height as f32 - 0.5;
    let x0 = x.floor();
    let y0 = y.floor();
    let fx = x - x0;
    let fy = y - y0;
    let (x0, y0) = (x0 as i32, y0 as i32);
    let texel = |i: i32, j: i32| {
        let i = wrap_index(i, w, texture.wrap_s);
        let j = wrap_index(j, h, texture.wrap_t);
        let t = texels[(texture.first_texel + (j * w + i) as u32) as usize];
        Vec3::new(t[0], t[1], t[2])
    };
    let top = texel(x0, y0) * (1.0 - fx) + texel(x0 + 1, y0) * fx;
    let bottom = texel(x0, y0 + 1) * (1.0 - fx) + texel(x0 + 1, y0 + 1) * fx;
    top * (1.0 - fy) + bottom * fy
}
