#version 460
#extension GL_EXT_samplerless_texture_functions : require
// Ray queries without shading, for the benchmark workloads: one invocation per ray of
// the input buffer, closest hit or any hit (mode in tile.height), the first ray of this
// dispatch in tile.origin_x and the count in tile.width. Mirrors the CPU side in
// src/bench.rs, which runs cpu::traverse::closest_hit / any_hit on the same rays.

layout(local_size_x = TRACE_WORKGROUP_SIZE) in;

#include "common.glsl"
#include "traverse.glsl"

struct GpuRay {
    vec3 origin;
    float t_max;
    vec3 direction;
    uint _pad;
};

struct GpuRayHit {
    float t;
    uint kind;
    uint index;
    uint _pad;
};

layout(set = 0, binding = BINDING_RAYS, std430) readonly buffer RayBuffer { GpuRay rays[]; };
layout(set = 0, binding = BINDING_RAY_HITS, std430) writeonly buffer RayHitBuffer { GpuRayHit ray_hits[]; };

void main() {
    if (gl_GlobalInvocationID.x >= not_inlined(tile.width)) {
        return;
    }
    uint index = tile.origin_x + gl_GlobalInvocationID.x;
    GpuRay r = rays[index];
    Ray ray = Ray(r.origin, r.direction);
    if (not_inlined(tile.height) == TRACE_ANY) {
        ray_hits[index] = GpuRayHit(0.0, any_hit(ray, r.t_max) ? 1u : 0u, 0u, 0u);
    } else {
        Hit hit = closest_hit(ray, r.t_max);
        // A triangle by its scene-order index: the GPU's triangle slots are not the CPU's.
        uint primitive = hit.kind == HIT_TRIANGLE ? load_triangle(hit.index).scene_index : hit.index;
        ray_hits[index] = GpuRayHit(hit.t, hit.kind, primitive, 0u);
    }
}
