#version 460
#extension GL_EXT_samplerless_texture_functions : require
#extension GL_EXT_control_flow_attributes : require
// Ray queries without shading, for the benchmark workloads: closest hit or any hit (mode
// in tile.height) for the rays of the input buffer, the first of this dispatch in
// tile.origin_x and the count in tile.width. tile.origin_y says how many rays each
// invocation takes: one, or a packet of TRACE_PACKET consecutive rays that walk the tree
// together where they point into one octant (the host picks, src/gpu/render.rs
// packets_pay). Mirrors the CPU side in src/bench.rs, which runs the CPU's packet
// queries on the same rays.

#define TRACE_PACKETS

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
    uint packet;
};

layout(set = 0, binding = BINDING_RAYS, std430) readonly buffer RayBuffer { GpuRay rays[]; };
layout(set = 0, binding = BINDING_RAY_HITS, std430) writeonly buffer RayHitBuffer { GpuRayHit ray_hits[]; };

// Ray `index` of the buffer alone.
void trace_one(uint index, uint mode) {
    GpuRay r = rays[index];
    Ray ray = Ray(r.origin, r.direction);
    if (mode == TRACE_ANY) {
        ray_hits[index] = GpuRayHit(0.0, any_hit(ray, r.t_max) ? 1u : 0u, 0u, 0u);
    } else {
        Hit hit = closest_hit(ray, r.t_max);
        // A triangle by its scene-order index: the GPU's triangle slots are not the CPU's.
        uint primitive = hit.kind == HIT_TRIANGLE ? load_triangle(hit.index).scene_index : hit.index;
        ray_hits[index] = GpuRayHit(hit.t, hit.kind, primitive, 0u);
    }
}

void main() {
    uint count = not_inlined(tile.width);
    // One ray per invocation.
    if (not_inlined(tile.origin_y) == 1u) {
        if (gl_GlobalInvocationID.x < count) {
            trace_one(tile.origin_x + gl_GlobalInvocationID.x, not_inlined(tile.height));
        }
        return;
    }
    uint first = TRACE_PACKET * gl_GlobalInvocationID.x;
    if (first >= count) {
        return;
    }
    uint base = tile.origin_x + first;
    uint mode = not_inlined(tile.height);
    Ray packet[TRACE_PACKET];
    float t_max[TRACE_PACKET];
    bool same_octant = true;
    [[unroll]] for (uint k = 0u; k < TRACE_PACKET; ++k) {
        // Past the last ray, lanes repeat it.
        GpuRay r = rays[base + min(k, count - 1u - first)];
        packet[k] = Ray(r.origin, r.direction);
        t_max[k] = r.t_max;
        same_octant = same_octant && octant_inverse(r.direction) == octant_inverse(packet[0].direction);
    }
    // Rays in different octants are faster one by one, as on the CPU (src/cpu/packet.rs).
    if (!same_octant) {
        for (uint k = 0u; k < min(TRACE_PACKET, count - first); ++k) {
            trace_one(base + k, mode);
        }
        return;
    }
    if (mode == TRACE_ANY) {
        uint analytic = 0u;
        if (FEATURE_ANALYTIC) {
            [[unroll]] for (uint k = 0u; k < TRACE_PACKET; ++k) {
                if (any_hit_analytic(packet[k], t_max[k])) {
                    analytic |= 1u << k;
                    t_max[k] = -1.0;
                }
            }
        }
        uint blocked = traverse_any_packet(packet, t_max, analytic);
        [[unroll]] for (uint k = 0u; k < TRACE_PACKET; ++k) {
            if (first + k < count) {
                ray_hits[base + k] = GpuRayHit(0.0, (blocked >> k) & 1u, 0u, 1u);
            }
        }
    } else {
        Hit hits[TRACE_PACKET];
        [[unroll]] for (uint k = 0u; k < TRACE_PACKET; ++k) {
            hits[k] = closest_hit_analytic(packet[k], t_max[k]);
        }
        traverse_closest_packet(packet, hits);
        [[unroll]] for (uint k = 0u; k < TRACE_PACKET; ++k) {
            Hit hit = hits[k];
            uint primitive = hit.kind == HIT_TRIANGLE ? load_triangle(hit.index).scene_index : hit.index;
            if (first + k < count) {
                ray_hits[base + k] = GpuRayHit(hit.t, hit.kind, primitive, 1u);
            }
        }
    }
}
