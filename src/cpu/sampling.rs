//! Deterministic random numbers for sample placement: the same integer hash in Rust and
//! GLSL (`shaders/sampling.glsl`), seeded by pixel and sample index, so an image is the
//! same on every run, every thread count and both backends.

/// PCG-based hash of one 32-bit word (Jarzynski and Olano, "Hash Functions for GPU
/// Rendering", JCGT 2020).
pub fn pcg_hash(input: u32) -> u32 {
    let state = input.wrapping_mul(747796405).wrapping_add(2891336453);
    let word = ((state >> ((state >> 28).wrapping_add(4))) ^ state).wrapping_mul(277803737);
    (word >> 22) ^ word
}

/// A number in `[0, 1)` for dimension `dimension` of sample `sample` of pixel `pixel`,
/// with 24 bits of precision (exactly representable, so both backends agree bit for bit).
pub fn random_unit(pixel: u32, sample: u32, dimension: u32) -> f32 {
    let h = pcg_hash(pixel ^ pcg_hash(sample.wrapping_mul(4).wrapping_add(dimension)));
    (h >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// Sub-pixel position of a sample: the pixel centre for one sample per pixel, otherwise a
/// jittered point in cell `sample` of a `columns × rows` grid, `columns = ceil(√spp)`
/// (strata are exact when `spp` is a square).
pub fn pixel_sample_offset(pixel: u32, sample: u32, spp: u32) -> (f32, f32) {
    if spp <= 1 {
        return (0.5, 0.5);
    }
    let columns = ceil_sqrt(spp);
    let rows = spp.div_ceil(columns);
    let cx = (sample % columns) as f32;
    let cy = (sample / columns) as f32;
    (
        (cx + random_unit(pixel, sample, 0)) / columns as f32,
        (cy + random_unit(pixel, sample, 1)) / rows as f32,
    )
}

/// The smallest `c` with `c² ≥ n`, in integers (GLSL's sqrt is not exact, so neither
/// side uses it).
pub fn ceil_sqrt(n: u32) -> u32 {
    let mut c = 1;
    while c * c < n {
        c += 1;
    }
    c
}

/// The seed of the random numbers at the `node`-th ray (in walk order) of the ray tree
/// of sample `sample` of pixel `pixel`.
pub fn shading_seed(pixel: u32, sample: u32, node: u32) -> u32 {
    pcg_hash(pcg_hash(pixel) ^ pcg_hash(sample.wrapping_mul(65536).wrapping_add(node)))
}

/// The seed of the Gouraud pass at vertex `vertex`.
pub fn vertex_seed(vertex: u32) -> u32 {
    pcg_hash(vertex ^ 0x8000_0000)
}

/// The seed of a flat-shaded triangle (scene order), the same for all its pixels so that
/// it keeps one colour under area lights.
pub fn triangle_seed(triangle: u32) -> u32 {
    pcg_hash(triangle ^ 0x4000_0000)
}

/// A number in `[0, 1)` for dimension `dimension` of sample `sample` of light `light`
/// at a shading point with `seed`.
pub fn light_random(seed: u32, light: u32, sample: u32, dimension: u32) -> f32 {
    let key = light
        .wrapping_mul(65536)
        .wrapping_add(sample.wrapping_mul(2))
        .wrapping_add(dimension);
    (pcg_hash(seed ^ pcg_hash(key)) >> 8) as f32 * (1.0 / 16_777_216.0)
}
