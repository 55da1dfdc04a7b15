// Texture decoding and sampling with glTF's wrap modes and filters. Mirrors
// src/cpu/texture.rs (decode_texel mirrors scene::decode_texel in src/scene/texture.rs).

float srgb_to_linear(float c) {
    return c <= 0.04045 ? c / 12.92 : pow((c + 0.055) / 1.055, 2.4);
}

vec4 decode_texel(uint word, uint encoding) {
    vec4 bytes = vec4(float(word & 0xffu), float((word >> 8) & 0xffu), float((word >> 16) & 0xffu),
                      float(word >> 24));
    if (encoding == TEXEL_LINEAR8) {
        return bytes * (1.0 / 255.0);
    }
    if (encoding == TEXEL_RGBE) {
        uint e = word >> 24;
        if (e == 0u) {
            return vec4(0.0, 0.0, 0.0, 1.0);
        }
        return vec4(ldexp(bytes.rgb + 0.5, ivec3(int(e) - 136)), 1.0);
    }
    return vec4(srgb_to_linear(bytes.r / 255.0), srgb_to_linear(bytes.g / 255.0), srgb_to_linear(bytes.b / 255.0),
                bytes.a / 255.0);
}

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

vec4 texel_at(GpuTexture tex, int i, int j) {
    int w = int(tex.width);
    i = wrap_index(i, w, tex.wrap_s);
    j = wrap_index(j, int(tex.height), tex.wrap_t);
    return decode_texel(load_texel(tex.first_texel + uint(j * w + i)), tex.encoding);
}

vec4 sample_texture(GpuTexture tex, vec2 uv) {
    float x = wrap_coordinate(uv.x, tex.wrap_s) * float(tex.width);
    float y = wrap_coordinate(uv.y, tex.wrap_t) * float(tex.height);
    if (tex.filter_mode == FILTER_NEAREST) {
        return texel_at(tex, int(floor(x)), int(floor(y)));
    }
    x -= 0.5;
    y -= 0.5;
    float x0 = floor(x);
    float y0 = floor(y);
    float fx = x - x0;
    float fy = y - y0;
    int ix = int(x0);
    int iy = int(y0);
    // The footprint's two columns and two rows, each wrapped once.
    int w = int(tex.width);
    int h = int(tex.height);
    int i0 = wrap_index(ix, w, tex.wrap_s);
    int i1 = wrap_index(ix + 1, w, tex.wrap_s);
    uint j0 = tex.first_texel + uint(wrap_index(iy, h, tex.wrap_t) * w);
    uint j1 = tex.first_texel + uint(wrap_index(iy + 1, h, tex.wrap_t) * w);
    vec4 top = decode_texel(load_texel(j0 + uint(i0)), tex.encoding) * (1.0 - fx)
             + decode_texel(load_texel(j0 + uint(i1)), tex.encoding) * fx;
    vec4 bottom = decode_texel(load_texel(j1 + uint(i0)), tex.encoding) * (1.0 - fx)
                + decode_texel(load_texel(j1 + uint(i1)), tex.encoding) * fx;
    return top * (1.0 - fy) + bottom * fy;
}

vec2 slot_uv(GpuTextureSlot slot, vec2 uv0, vec2 uv1) {
    vec3 h = vec3(slot.tex_coord == 1u ? uv1 : uv0, 1.0);
    return vec2(dot(slot.row_u, h), dot(slot.row_v, h));
}

vec2 environment_uv(vec3 d, float s, float c) {
    float x = c * d.x + s * d.z;
    float z = -s * d.x + c * d.z;
    float u = 0.5 + atan(x, -z) * (0.5 / 3.14159265358979);
    float v = acos(clamp(d.y, -1.0, 1.0)) * (1.0 / 3.14159265358979);
    return vec2(u, v);
}
