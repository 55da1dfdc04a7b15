#version 460
#extension GL_EXT_samplerless_texture_functions : require
// One invocation per pixel of the tile in the push constants: the Whitted ray tree of
// each camera ray (shading with shadow rays at every hit), the mean over the samples.
// Mirrors src/cpu/mod.rs.

#include "abi.glsl"

layout(local_size_x = RENDER_WORKGROUP_WIDTH, local_size_y = RENDER_WORKGROUP_HEIGHT) in;

#include "common.glsl"
#include "traverse.glsl"
#include "shading.glsl"

// The output `pixels` is the band of image rows this dispatch writes, bound at a dynamic
// offset (a whole image may exceed maxStorageBufferRange): its element 0 is pixel
// push.output_first_pixel.

Ray primary_ray(uint x, uint y, vec2 offset) {
    float px = 2.0 * (float(x) + offset.x) / float(frame.width) - 1.0;
    float py = 1.0 - 2.0 * (float(y) + offset.y) / float(frame.height);
    vec3 image_offset = px * frame.right + py * frame.up;
    if (not_inlined(frame.projection) == PROJECTION_ORTHOGRAPHIC) {
        return Ray(frame.eye + image_offset + frame.near * frame.forward, frame.forward);
    }
    vec3 direction = normalize(frame.forward + image_offset);
    vec3 origin = frame.near > 0.0 ? frame.eye + direction * (frame.near / dot(direction, frame.forward)) : frame.eye;
    return Ray(origin, direction);
}

void main() {
    // Eight consecutive invocations (one SIMD row on lavapipe) cover a 4 x 2 block of
    // pixels rather than a row of eight: their rays stay closer together. The bit
    // arithmetic is that of an 8 x 8 workgroup (src/abi/kernels.rs asserts it).
    uint i = gl_LocalInvocationIndex;
    uvec2 in_group = uvec2((i >> 3u & 1u) * 4u + (i & 3u), (i >> 4u) * 2u + (i >> 2u & 1u));
    uvec2 local = spread_group(push.group_stride) * gl_WorkGroupSize.xy + in_group;
    if (local.x >= not_inlined(push.width) || local.y >= not_inlined(push.height)) {
        return;
    }
    uint x = push.origin_x + local.x;
    uint y = push.origin_y + local.y;
    uint pixel_index = y * frame.width + x;
    if (FEATURE_AOV) {
        vec4 value = vec4(aov_value(primary_ray(x, y, vec2(0.5)), not_inlined(push.aov), pixel_index), 1.0);
        pixels[pixel_index - push.output_first_pixel] = value;
        return;
    }
    vec3 sum = vec3(0.0);
    uint spp = not_inlined(frame.spp);
    for (uint s = 0u; s < spp; ++s) {
        sum += trace(primary_ray(x, y, pixel_sample_offset(pixel_index, s, spp)), pixel_index, s);
    }
    pixels[pixel_index - push.output_first_pixel] = vec4(sum / float(spp), 1.0);
}
