// Bilinear texture sampling with glTF's wrap modes. Mirrors src/cpu/texture.rs.

float wrap_coordinate(float c, uint mode) {
    if (mode == WRAP_CLAMP_TO_EDGE) {
        return clamp(c, 0.0, 1.0);
    }
    if (mode == WRAP_MIRRORED_REPEAT) {
        return c - 2.0 * floor(0.5 * c);
    }
    return c - floor(c);
}

int wrap_index(int i, int n, uint mode) {
    if (mode == WRAP_CLAMP_TO_EDGE) {
        return clamp(i, 0, n - 1);
    }
    if (mode == WRAP_MIRRORED_REPEAT) {
        int period = 2 * n;
        int k = i < 0 ? i + period : (i >= period ? i - period : i);
        return k < n ? k : period - 1 - k;
    }
    return i < 0 ? i + n : (i >= n ? i - n : i);
}

vec3 texel_at(GpuTexture tex, int i, int j) {
    int w = int(tex.width);
    i = wrap_index(i, w, tex.wrap_s);
    j = wrap_index(j, int(tex.height), tex.wrap_t);
    return load_texel(tex.first_texel + uint(j * w + i)).rgb;
}

vec3 sample_texture(GpuTexture tex, vec2 uv) {
    float x = wrap_coordinate(uv.x, tex.wrap_s) * float(tex.width) - 0.5;
    float y = wrap_coordinate(uv.y, tex.wrap_t) * float(tex.height) - 0.5;
    float x0 = floor(x);
    float y0 = floor(y);
    float fx = x - x0;
    float fy = y - y0;
    int ix = int(x0);
    int iy = int(y0);
    vec3 top = texel_at(tex, ix, iy) * (1.0 - fx) + texel_at(tex, ix + 1, iy) * fx;
    vec3 bottom = texel_at(tex, ix, iy + 1) * (1.0 - fx) + texel_at(tex, ix + 1, iy + 1) * fx;
    return top * (1.0 - fy) + bottom * fy;
}
