#version 460
#extension GL_EXT_samplerless_texture_functions : require
#extension GL_EXT_control_flow_attributes : require
// Ray queries without shading, for the benchmark workloads: closest hit or any hit (mode
// in tile.height) for the rays of the input buffer, the first of this dispatch in
// tile.origin_x and the count in tile.width. tile.origin_y says how invocations take the
// rays (TraceScheme in src/gpu/render.rs): one each; a packet of TRACE_PACKET consecutive
// rays each, which walk the tree together where they point into one octant; or, with
// TRACE_REFILLED, one after another, each invocation taking its next ray as soon as its
// last is done. Mirrors the CPU side in src/bench.rs, which runs the CPU's packet queries
// on the same rays.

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
    uint walk;
};

layout(set = 0, binding = BINDING_RAYS, std430) readonly buffer RayBuffer { GpuRay rays[]; };
layout(set = 0, binding = BINDING_RAY_HITS, std430) writeonly buffer RayHitBuffer { GpuRayHit ray_hits[]; };

// The closest hit of the ray in slot `slot`, walked as `walk` says (WALK_*).
void write_closest(uint slot, Hit hit, uint walk) {
    // A triangle by its scene-order index: the GPU's triangle slots are not the CPU's.
    uint primitive = hit.kind == HIT_TRIANGLE ? load_triangle(hit.index).scene_index : hit.index;
    ray_hits[slot] = GpuRayHit(hit.t, hit.kind, primitive, walk);
}

// Whether the ray in slot `slot` is blocked, walked as `walk` says.
void write_any(uint slot, bool blocked, uint walk) {
    ray_hits[slot] = GpuRayHit(0.0, blocked ? 1u : 0u, 0u, walk);
}

// Ray `index` of the buffer alone.
void trace_one(uint index, uint mode) {
    GpuRay r = rays[index];
    Ray ray = Ray(r.origin, r.direction);
    if (mode == TRACE_ANY) {
        write_any(index, any_hit(ray, r.t_max), WALK_ALONE);
    } else {
        write_closest(index, closest_hit(ray, r.t_max), WALK_ALONE);
    }
}

// Rays gl_GlobalInvocationID.x, and every `stride`-th after it, of this dispatch, one
// after another: an invocation takes its next ray as soon as its last is done, rather
// than idling until the slowest lane of its SIMD row is done.
void trace_refilled(uint count, uint mode) {
    uint stride = gl_NumWorkGroups.x * gl_WorkGroupSize.x;
    uint index = gl_GlobalInvocationID.x;
    if (index >= count) {
        return;
    }
    bool fresh = true;
    Ray ray;
    vec3 inv_dir;
    uint octant;
    Hit hit;
    uvec2 stack[STACK_SIZE];
    uint stack_size = 0u;
    uvec2 node_group = uvec2(0u);
    for (;;) {
        if (fresh) {
            GpuRay r = rays[tile.origin_x + index];
            ray = Ray(r.origin, r.direction);
            inv_dir = safe_inverse(ray.direction);
            octant = octant_inverse(ray.direction);
            if (mode == TRACE_ANY) {
                hit = hit_none(r.t_max);
                if (any_hit_analytic(ray, r.t_max)) {
                    hit.kind = 1u;
                }
            } else {
                hit = closest_hit_analytic(ray, r.t_max);
            }
            bool walk = not_inlined(frame.node_count) != 0u && !(mode == TRACE_ANY && hit.kind != HIT_NONE)
                && meets_root(ray.origin, inv_dir, hit.t);
            node_group = walk ? uvec2(0u, 0x80000000u) : uvec2(0u);
            stack_size = 0u;
            fresh = false;
        }
        uvec2 triangle_group = uvec2(0u);
        if ((node_group.y & 0xff000000u) != 0u) {
            uint child = next_child(node_group, octant);
            if ((node_group.y & 0xff000000u) != 0u) {
                stack[stack_size++] = node_group;
            }
            visit_node(child, ray.origin, inv_dir, octant, hit.t, node_group, triangle_group);
        }
        bool done = false;
        while (triangle_group.y != 0u) {
            uint i = next_triangle(triangle_group);
            vec3 tuv;
            if (intersect_triangle(ray, load_triangle(i), hit.t, tuv)) {
                if (mode == TRACE_ANY) {
                    hit.kind = 1u;
                    done = true;
                    break;
                }
                hit = Hit(tuv.x, HIT_TRIANGLE, i, tuv.y, tuv.z);
            }
        }
        if (!done && (node_group.y & 0xff000000u) == 0u) {
            if (stack_size == 0u) {
                done = true;
            } else {
                node_group = stack[--stack_size];
            }
        }
        if (done) {
            uint slot = tile.origin_x + index;
            if (mode == TRACE_ANY) {
                write_any(slot, hit.kind != HIT_NONE, WALK_REFILLED);
            } else {
                write_closest(slot, hit, WALK_REFILLED);
            }
            index += stride;
            if (index >= count) {
                return;
            }
            fresh = true;
        }
    }
}

void main() {
    uint count = not_inlined(tile.width);
    if (not_inlined(tile.origin_y) == TRACE_REFILLED) {
        trace_refilled(count, not_inlined(tile.height));
        return;
    }
    // One ray or packet per invocation, the workgroups spread over the list.
    uint invocation = list_invocation();
    if (not_inlined(tile.origin_y) == 1u) {
        if (invocation < count) {
            trace_one(tile.origin_x + invocation, not_inlined(tile.height));
        }
        return;
    }
    uint first = TRACE_PACKET * invocation;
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
        [[unroll]] for (uint k = 0u; k < TRACE_PACKET; ++k) {
            if (any_hit_analytic(packet[k], t_max[k])) {
                analytic |= 1u << k;
                t_max[k] = -1.0;
            }
        }
        uint blocked = traverse_any_packet(packet, t_max, analytic);
        [[unroll]] for (uint k = 0u; k < TRACE_PACKET; ++k) {
            if (first + k < count) {
                write_any(base + k, ((blocked >> k) & 1u) != 0u, WALK_PACKET);
            }
        }
    } else {
        Hit hits[TRACE_PACKET];
        [[unroll]] for (uint k = 0u; k < TRACE_PACKET; ++k) {
            hits[k] = closest_hit_analytic(packet[k], t_max[k]);
        }
        traverse_closest_packet(packet, hits);
        [[unroll]] for (uint k = 0u; k < TRACE_PACKET; ++k) {
            if (first + k < count) {
                write_closest(base + k, hits[k], WALK_PACKET);
            }
        }
    }
}
