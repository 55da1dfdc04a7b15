//! PNG previews of the outputs beside an image, for viewers that cannot show EXR: each
//! output's values mapped to a visible range, pixels the camera ray misses black.

use glam::Vec3;

use specula::{Aov, Image};

/// The preview of `aov`'s values, in linear [0, 1].
pub(super) fn preview(aov: Aov, values: &Image) -> Image {
    let pixels = match aov {
        Aov::Depth => {
            // Near white, far dark grey, logarithmic from the nearest hit to the 99th
            // percentile of this frame's depths (a floor to the horizon would flatten a
            // linear scale).
            let mut depths: Vec<f32> = values
                .pixels
                .iter()
                .map(|v| v.x)
                .filter(|&d| d > 0.0)
                .collect();
            depths.sort_by(f32::total_cmp);
            let near = depths.first().copied().unwrap_or(0.0);
            let far = depths.get(depths.len() * 99 / 100).copied().unwrap_or(near);
            let span = (far / near).ln().max(f32::MIN_POSITIVE);
            values
                .pixels
                .iter()
                .map(|v| {
                    if v.x > 0.0 {
                        Vec3::splat(1.0 - 0.8 * ((v.x / near).ln() / span).clamp(0.0, 1.0))
                    } else {
                        Vec3::ZERO
                    }
                })
                .collect()
        }
        // The usual normal-map colours: x, y, z from [−1, 1] to [0, 1].
        Aov::Normal => map_hits(values, |n| 0.5 * n + 0.5),
        Aov::Albedo | Aov::Shadow | Aov::Color => values.pixels.clone(),
        // One colour per primitive, from a hash of its kind and index.
        Aov::Primitive => map_hits(values, |p| {
            let h = hash((p.x as u32).wrapping_mul(0x9e37_79b9) ^ p.y as u32);
            let channel = |shift: u32| 0.25 + 0.75 * ((h >> shift) & 0xff) as f32 / 255.0;
            Vec3::new(channel(0), channel(8), channel(16))
        }),
    };
    Image {
        width: values.width,
        height: values.height,
        pixels,
    }
}

/// `f` of every pixel a camera ray hit (its values are not all zero), black elsewhere.
fn map_hits(values: &Image, f: impl Fn(Vec3) -> Vec3) -> Vec<Vec3> {
    values
        .pixels
        .iter()
        .map(|&v| if v == Vec3::ZERO { Vec3::ZERO } else { f(v) })
        .collect()
}

/// PCG's output permutation of one step: well spread bits from a small integer.
fn hash(x: u32) -> u32 {
    let state = x.wrapping_mul(747_796_405).wrapping_add(2_891_336_453);
    let word = ((state >> ((state >> 28) + 4)) ^ state).wrapping_mul(277_803_737);
    (word >> 22) ^ word
}
