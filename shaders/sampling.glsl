// Deterministic sample placement. Mirrors src/cpu/sampling.rs.

uint pcg_hash(uint input_word) {
    uint state = input_word * 747796405u + 2891336453u;
    uint word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

float random_unit(uint pixel, uint sample_index, uint dimension) {
    uint h = pcg_hash(pixel ^ pcg_hash(sample_index * 4u + dimension));
    return float(h >> 8u) * (1.0 / 16777216.0);
}

uint ceil_sqrt(uint n) {
    uint c = 1u;
    while (c * c < n) {
        c += 1u;
    }
    return c;
}

uint shading_seed(uint pixel, uint sample_index, uint node) {
    return pcg_hash(pcg_hash(pixel) ^ pcg_hash(sample_index * 65536u + node));
}

uint vertex_seed(uint vertex_index) {
    return pcg_hash(vertex_index ^ 0x80000000u);
}

uint triangle_seed(uint triangle) {
    return pcg_hash(triangle ^ 0x40000000u);
}

float light_random(uint seed, uint light, uint sample_index, uint dimension) {
    uint key = light * 65536u + sample_index * 2u + dimension;
    return float(pcg_hash(seed ^ pcg_hash(key)) >> 8u) * (1.0 / 16777216.0);
}

vec2 pixel_sample_offset(uint pixel, uint sample_index, uint spp) {
    if (spp <= 1u) {
        return vec2(0.5);
    }
    uint columns = ceil_sqrt(spp);
    uint rows = (spp + columns - 1u) / columns;
    float cx = float(sample_index % columns);
    float cy = float(sample_index / columns);
    return vec2((cx + random_unit(pixel, sample_index, 0u)) / float(columns),
                (cy + random_unit(pixel, sample_index, 1u)) / float(rows));
}
