#version 460
#extension GL_EXT_samplerless_texture_functions : require
#extension GL_EXT_control_flow_attributes : require
// Ray queries without shading, for the benchmark workloads and the library's tracing:
// closest hit or any hit (push.query) for the rays of the bound chunk, the first of this
// dispatch at push.first_ray and push.ray_count of them. push.scheme says how invocations
// take the rays (TraceScheme in src/abi/trace.rs): one each; a packet of TRACE_PACKET
// consecutive rays each, which walk the tree together where they point into one octant;
// or refilled, one after another, each invocation taking its next ray as soon as its last
// is done. Mirrors the CPU side in src/cpu/mod.rs (trace_into), which runs the CPU's packet queries on
// the same rays.

#include "abi.glsl"

layout(local_size_x = TRACE_WORKGROUP_SIZE) in;

#include "common.glsl"
#include "traverse.glsl"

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
void trace_one(uint index, uint query) {
    GpuRay r = rays[index];
    Ray ray = Ray(r.origin, r.direction);
    if (query == QUERY_ANY) {
        write_any(index, any_hit(ray, r.t_max), WALK_ALONE);
    } else {
        write_closest(index, closest_hit(ray, r.t_max), WALK_ALONE);
    }
}

// Ray `index` of the dispatch as a refilled invocation takes it up: its hit with the
// planes and spheres (for any hits, kind 1 where one blocks it), and the group its walk
// of the tree starts from (none where it misses the tree or is blocked already).
void start_refilled(uint index, uint query, out Ray ray, out vec3 inv_dir, out Shear shear, out uint octant,
                    out Hit hit, out uvec2 node_group) {
    GpuRay r = rays[push.first_ray + index];
    ray = Ray(r.origin, r.direction);
    inv_dir = safe_inverse(ray.direction);
    shear = shear_of(ray.direction);
    octant = octant_inverse(ray.direction);
    if (query == QUERY_ANY) {
        hit = hit_none(r.t_max);
        if (any_hit_analytic(ray, r.t_max)) {
            hit.kind = 1u;
        }
    } else {
        hit = closest_hit_analytic(ray, r.t_max);
    }
    bool walk = not_inlined(frame.node_count) != 0u && !(query == QUERY_ANY && hit.kind != HIT_NONE)
        && meets_root(ray.origin, inv_dir, hit.t);
    node_group = walk ? ROOT_GROUP : uvec2(0u);
}

// Rays gl_GlobalInvocationID.x, and every `stride`-th after it, of this dispatch, one
// after another: an invocation takes its next ray as soon as its last is done, within
// the same walk of the tree, rather than idling until the slowest lane of its SIMD row
// is done.
void trace_refilled(uint count, uint query) {
    uint stride = gl_NumWorkGroups.x * gl_WorkGroupSize.x;
    uint index = gl_GlobalInvocationID.x;
    if (index >= count) {
        return;
    }
    Ray ray;
    vec3 inv_dir;
    Shear shear;
    uint octant;
    Hit hit;
    uvec2 node_group;
    uvec2 stack[STACK_SIZE];
    uint stack_size = 0u;
    start_refilled(index, query, ray, inv_dir, shear, octant, hit, node_group);
#define WALK_VISIT(child) visit_node(child, ray.origin, inv_dir, octant, hit.t, node_group, triangle_group)
    // An any-hit ray found blocked empties its walk, which ends it.
#define WALK_TEST(slot)                                     \
    if (hits_triangle(ray, shear, slot, hit) && query == QUERY_ANY) { \
        hit.kind = 1u;                                      \
        triangle_group.y = 0u;                              \
        node_group.y = 0u;                                  \
        stack_size = 0u;                                    \
    }
#define WALK_DONE                                                           \
    uint slot = push.first_ray + index;                                     \
    if (query == QUERY_ANY) {                                               \
        write_any(slot, hit.kind != HIT_NONE, WALK_REFILLED);               \
    } else {                                                                \
        write_closest(slot, hit, WALK_REFILLED);                            \
    }                                                                       \
    index += stride;                                                        \
    if (index >= count) {                                                   \
        return;                                                             \
    }                                                                       \
    start_refilled(index, query, ray, inv_dir, shear, octant, hit, node_group); \
    stack_size = 0u
    WALK_WIDE_TREE(octant)
#undef WALK_VISIT
#undef WALK_TEST
#undef WALK_DONE
}

void main() {
    uint count = not_inlined(push.ray_count);
    uint scheme = not_inlined(push.scheme);
    uint query = not_inlined(push.query);
    if (scheme == TRACE_SCHEME_REFILLED) {
        trace_refilled(count, query);
        return;
    }
    // One ray or packet per invocation, the workgroups spread over the list.
    uint invocation = list_invocation(push.group_stride);
    if (scheme == TRACE_SCHEME_ONE) {
        if (invocation < count) {
            trace_one(push.first_ray + invocation, query);
        }
        return;
    }
    uint first = TRACE_PACKET * invocation;
    if (first >= count) {
        return;
    }
    uint base = push.first_ray + first;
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
            trace_one(base + k, query);
        }
        return;
    }
    if (query == QUERY_ANY) {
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
