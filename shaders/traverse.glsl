// Ray queries: closest hit and any hit against planes, spheres and the BVH's triangles.
// The queries and the primitive tests of src/cpu/traverse.rs; the tree walked is the
// GPU's compressed eight-wide one (GpuWideNode), where the CPU walks the binary tree.

struct Ray {
    vec3 origin;
    vec3 direction;
};

struct Hit {
    float t;
    uint kind;
    uint index;
    float u;
    float v;
};

Hit hit_none(float t_max) {
    return Hit(t_max, HIT_NONE, 0u, 0.0, 0.0);
}

float safe_inverse_component(float c) {
    if (abs(c) < 1e-20) {
        return (floatBitsToUint(c) & 0x80000000u) != 0u ? -1e20 : 1e20;
    }
    return 1.0 / c;
}

vec3 safe_inverse(vec3 d) {
    return vec3(safe_inverse_component(d.x), safe_inverse_component(d.y), safe_inverse_component(d.z));
}

// min and max written as comparisons. GLSL's min and max return the other operand where
// one is NaN, which lavapipe pays for with two more instructions each; no operand of the
// slab test is NaN (safe_inverse keeps the inverse direction finite), and for all others
// the comparison gives the same value.
float min_of(float a, float b) {
    return a < b ? a : b;
}

float max_of(float a, float b) {
    return a > b ? a : b;
}

vec3 min_of(vec3 a, vec3 b) {
    return mix(b, a, lessThan(a, b));
}

vec3 max_of(vec3 a, vec3 b) {
    return mix(b, a, greaterThan(a, b));
}

// The shear of the watertight ray/triangle test (Woop, Benthin and Wald, "Watertight
// Ray/Triangle Intersection", JCGT 2(1), 2013): k.z is the axis of the direction's largest
// magnitude, k.x and k.y the others in the order that keeps the winding, and s shears the
// ray onto +z. Computed once a ray, as `Shear::of` in src/cpu/traverse.rs.
struct Shear {
    uvec3 k;
    vec3 s;
};

Shear shear_of(vec3 d) {
    vec3 a = abs(d);
    uint kz = a.x > a.y ? (a.x > a.z ? 0u : 2u) : (a.y > a.z ? 1u : 2u);
    uint kx = kz == 2u ? 0u : kz + 1u;
    uint ky = kx == 2u ? 0u : kx + 1u;
    if (d[kz] < 0.0) {
        uint swap = kx;
        kx = ky;
        ky = swap;
    }
    precise float inv = 1.0 / d[kz];
    precise vec3 s = vec3(d[kx] * inv, d[ky] * inv, inv);
    return Shear(uvec3(kx, ky, kz), s);
}

// The watertight test, both faces: a ray through an edge or a vertex that triangles share
// hits at least one of them. Returns true with (t, u, v) (u weighting v1, v weighting v2)
// on a hit at 0 < t < t_max. `precise` keeps every operation apart, as the CPU's are
// (a fused multiply-add would round an edge's two triangles differently).
bool intersect_triangle(Ray ray, Shear sh, GpuTriangle tri, float t_max, out vec3 tuv) {
    tuv = vec3(0.0);
    precise vec3 a = tri.v0 - ray.origin;
    precise vec3 b = tri.v1 - ray.origin;
    precise vec3 c = tri.v2 - ray.origin;
    precise float ax = a[sh.k.x] - sh.s.x * a[sh.k.z];
    precise float ay = a[sh.k.y] - sh.s.y * a[sh.k.z];
    precise float bx = b[sh.k.x] - sh.s.x * b[sh.k.z];
    precise float by = b[sh.k.y] - sh.s.y * b[sh.k.z];
    precise float cx = c[sh.k.x] - sh.s.x * c[sh.k.z];
    precise float cy = c[sh.k.y] - sh.s.y * c[sh.k.z];
    precise float u = cx * by - cy * bx;
    precise float v = ax * cy - ay * cx;
    precise float w = bx * ay - by * ax;
    if ((u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0)) {
        return false;
    }
    precise float det = u + v + w;
    if (det == 0.0) {
        return false;
    }
    precise float az = sh.s.z * a[sh.k.z];
    precise float bz = sh.s.z * b[sh.k.z];
    precise float cz = sh.s.z * c[sh.k.z];
    precise float inv_det = 1.0 / det;
    precise float t = (u * az + v * bz + w * cz) * inv_det;
    tuv = vec3(t, v * inv_det, w * inv_det);
    return t > 0.0 && t < t_max;
}

bool intersect_sphere(Ray ray, GpuSphere sphere, float t_max, out float t) {
    t = 0.0;
    vec3 oc = ray.origin - sphere.center;
    float b = dot(oc, ray.direction);
    float c = dot(oc, oc) - sphere.radius * sphere.radius;
    float discriminant = b * b - c;
    if (discriminant < 0.0) {
        return false;
    }
    float root = sqrt(discriminant);
    float t_near = -b - root;
    if (t_near > 0.0 && t_near < t_max) {
        t = t_near;
        return true;
    }
    float t_far = -b + root;
    t = t_far;
    return t_far > 0.0 && t_far < t_max;
}

bool intersect_plane(Ray ray, GpuPlane plane, float t_max, out float t) {
    float denominator = dot(plane.normal, ray.direction);
    t = 0.0;
    if (denominator == 0.0) {
        return false;
    }
    t = -(dot(plane.normal, ray.origin) + plane.d) / denominator;
    return t > 0.0 && t < t_max;
}

// Both traversals walk the compressed eight-wide tree as Ylitie, Karras and Laine do
// ("Efficient Incoherent Ray Traversal on GPUs Through Compressed Wide BVHs", HPG 2017):
// a node's hit children form a group, a mask of bits in the top byte ordered nearest
// first for the ray's octant, and its hit leaves a mask of triangle bits in the low 24.
// The stack holds the groups not yet visited. lavapipe calls a function for each texel
// fetch: five fetch a node's eight child boxes, where the binary tree took one for each.

// Per byte, which bits of a child's meta byte to flip for the ray's octant: an inner
// child's slot, XORed with this, is its place in the nearest-first order.
uint octant_inverse(vec3 d) {
    return (d.x < 0.0 ? 0u : 0x04040404u) | (d.y < 0.0 ? 0u : 0x02020202u) | (d.z < 0.0 ? 0u : 0x01010101u);
}

uint byte_of(uvec2 bytes, uint c) {
    return ((c < 4u ? bytes.x : bytes.y) >> (8u * (c & 3u))) & 0xffu;
}

// SLAB_FAR_SCALE (src/abi/trace.rs) enlarges every slab test's far distance.

// Child c's box in its node's grid: the quantized planes, 0 to 255 on each axis.
void child_box(GpuWideNode n, uint c, out vec3 lo, out vec3 hi) {
    lo = vec3(float(byte_of(n.min_x, c)), float(byte_of(n.min_y, c)), float(byte_of(n.min_z, c)));
    hi = vec3(float(byte_of(n.max_x, c)), float(byte_of(n.max_y, c)), float(byte_of(n.max_z, c)));
}

// The slab test of a child's box (lo, hi in the node's grid) for a ray whose distances to
// the grid's planes are q * scale + shift: whether the ray meets it within (0, t_max).
bool meets_child(vec3 lo, vec3 hi, vec3 scale, vec3 shift, float t_max) {
    vec3 t0 = lo * scale + shift;
    vec3 t1 = hi * scale + shift;
    vec3 near = min_of(t0, t1);
    vec3 far = max_of(t0, t1);
    float t_near = max_of(max_of(max_of(near.x, near.y), near.z), 0.0);
    float t_far = min_of(min_of(min_of(far.x, far.y), far.z), t_max) * SLAB_FAR_SCALE;
    return t_near <= t_far;
}

// The bits a met child with meta byte `meta` adds to its node's hit mask.
uint child_hit_bits(uint meta, uint octant) {
    // Inner children have bits 3 and 4 set: their slot is reordered by the octant.
    bool inner = (meta & (meta << 1u) & 0x10u) != 0u;
    uint bit_index = (meta ^ (inner ? (octant & 0xffu) : 0u)) & 0x1fu;
    return ((meta >> 5u) & 7u) << bit_index;
}

// The hit mask of node n's children within (0, t_max): for each inner child hit, its
// order bit in the top byte; for each leaf hit, its triangles' bits in the low 24.
uint intersect_children(GpuWideNode n, vec3 origin, vec3 inv_dir, uint octant, float t_max) {
    uvec3 e = (uvec3(n.e_imask, n.e_imask >> 8u, n.e_imask >> 16u) & 0xffu) << 23u;
    vec3 scale = uintBitsToFloat(e) * inv_dir;
    vec3 shift = (n.p - origin) * inv_dir;
    uint hit_mask = 0u;
    for (uint c = 0u; c < 8u; ++c) {
        uint meta = byte_of(n.meta, c);
        if (meta == 0u) {
            continue;
        }
        vec3 lo;
        vec3 hi;
        child_box(n, c, lo, hi);
        if (meets_child(lo, hi, scale, shift, t_max)) {
            hit_mask |= child_hit_bits(meta, octant);
        }
    }
    return hit_mask;
}

// Whether the ray meets the tree's root box within (0, t_max), from the frame: most
// shadow rays of an open scene miss it, without a fetch.
bool meets_root(vec3 origin, vec3 inv_dir, float t_max) {
    vec3 t0 = (frame.bvh_min - origin) * inv_dir;
    vec3 t1 = (frame.bvh_max - origin) * inv_dir;
    vec3 near = min_of(t0, t1);
    vec3 far = max_of(t0, t1);
    float t_near = max_of(max_of(max_of(near.x, near.y), near.z), 0.0);
    return t_near <= min_of(min_of(min_of(far.x, far.y), far.z), t_max) * SLAB_FAR_SCALE;
}

// The node of the nearest child left in a node group, which it removes from the group.
uint next_child(inout uvec2 group, uint octant) {
    uint bits = group.y;
    uint order = uint(findMSB(bits));
    group.y &= ~(1u << order);
    uint slot = (order - 24u) ^ (octant & 0xffu);
    // The inner children are stored in slot order: count those in lower slots (the low
    // byte of a group is its node's inner mask).
    return group.x + bitCount(bits & ~(0xffffffffu << slot));
}

// Visits node `child`: the groups of its children the ray meets within (0, t_max), its
// inner children (with the node's inner mask in the low byte) and its triangles.
void visit_node(uint child, vec3 origin, vec3 inv_dir, uint octant, float t_max, out uvec2 node_group,
                out uvec2 triangle_group) {
    GpuWideNode n = load_node(child);
    uint hit_mask = intersect_children(n, origin, inv_dir, octant, t_max);
    node_group = uvec2(n.child_base, (hit_mask & 0xff000000u) | (n.e_imask >> 24u));
    triangle_group = uvec2(n.primitive_base, hit_mask & 0x00ffffffu);
}

// The slot of a triangle left in a triangle group, which it removes from the group.
uint next_triangle(inout uvec2 group) {
    uint k = uint(findMSB(group.y));
    group.y &= ~(1u << k);
    return group.x + k;
}

// The walk of the wide tree, written once for every query and kind of ray (obvhs's
// traverse! macro is the model). The caller declares `node_group` (the children of the
// node visited last that are still to enter, nearest first for the octant), `stack` and
// `stack_size` (the groups put aside), and defines three hooks: WALK_VISIT(child) sets
// node_group and triangle_group from node `child`, the children and triangles its rays
// meet; WALK_TEST(slot) tests the triangle in `slot` (and may leave the walk, or empty it
// to end it); WALK_DONE runs when no group is left, and leaves the walk or starts
// another ray (the trace kernel's refilled invocations).
#define WALK_WIDE_TREE(octant)                                      \
    for (;;) {                                                      \
        uvec2 triangle_group = uvec2(0u);                           \
        if ((node_group.y & 0xff000000u) != 0u) {                   \
            uint child = next_child(node_group, octant);            \
            if ((node_group.y & 0xff000000u) != 0u) {               \
                stack[stack_size++] = node_group;                   \
            }                                                       \
            WALK_VISIT(child);                                      \
        }                                                           \
        while (triangle_group.y != 0u) {                            \
            WALK_TEST(next_triangle(triangle_group));               \
        }                                                           \
        if ((node_group.y & 0xff000000u) == 0u) {                   \
            if (stack_size == 0u) {                                 \
                WALK_DONE;                                          \
            } else {                                                \
                node_group = stack[--stack_size];                   \
            }                                                       \
        }                                                           \
    }

// The group of the root alone, as the group of a parent above it would hold it.
const uvec2 ROOT_GROUP = uvec2(0u, 0x80000000u);

// Whether triangle `slot` is hit within (0, hit.t): then `hit` becomes it.
bool hits_triangle(Ray ray, Shear shear, uint slot, inout Hit hit) {
    vec3 tuv;
    if (intersect_triangle(ray, shear, load_triangle(slot), hit.t, tuv)) {
        hit = Hit(tuv.x, HIT_TRIANGLE, slot, tuv.y, tuv.z);
        return true;
    }
    return false;
}

// One ray's walk of the tree: for its closest hit (any_hit false: `hit` takes each nearer
// triangle within (0, hit.t)), or for whether a triangle blocks it within (0, hit.t)
// (any_hit true: the answer). The callers pass any_hit as a constant, so each inlined
// copy keeps only its own query's code.
bool walk_single(Ray ray, inout Hit hit, bool any_hit) {
    if (not_inlined(frame.node_count) == 0u) {
        return false;
    }
    vec3 inv_dir = safe_inverse(ray.direction);
    if (!meets_root(ray.origin, inv_dir, hit.t)) {
        return false;
    }
    uint octant = octant_inverse(ray.direction);
    Shear shear = shear_of(ray.direction);
    uvec2 stack[STACK_SIZE];
    uint stack_size = 0u;
    uvec2 node_group = ROOT_GROUP;
#define WALK_VISIT(child) visit_node(child, ray.origin, inv_dir, octant, hit.t, node_group, triangle_group)
#define WALK_TEST(slot) if (hits_triangle(ray, shear, slot, hit) && any_hit) { return true; }
#define WALK_DONE return false
    WALK_WIDE_TREE(octant)
#undef WALK_VISIT
#undef WALK_TEST
#undef WALK_DONE
}

// The closest hit of a ray with the planes and spheres, within (0, t_max).
Hit closest_hit_analytic(Ray ray, float t_max) {
    Hit hit = hit_none(t_max);
    if (FEATURE_ANALYTIC) {
        for (uint i = 0u; i < plane_count(); ++i) {
            float t;
            if (intersect_plane(ray, load_plane(i), hit.t, t)) {
                hit = Hit(t, HIT_PLANE, i, 0.0, 0.0);
            }
        }
        for (uint i = 0u; i < sphere_count(); ++i) {
            float t;
            if (intersect_sphere(ray, load_sphere(i), hit.t, t)) {
                hit = Hit(t, HIT_SPHERE, i, 0.0, 0.0);
            }
        }
    }
    return hit;
}

Hit closest_hit(Ray ray, float t_max) {
    Hit hit = closest_hit_analytic(ray, t_max);
    walk_single(ray, hit, false);
    return hit;
}

// Whether a ray meets a plane or a sphere within (0, t_max).
bool any_hit_analytic(Ray ray, float t_max) {
    if (FEATURE_ANALYTIC) {
        for (uint i = 0u; i < plane_count(); ++i) {
            float t;
            if (intersect_plane(ray, load_plane(i), t_max, t)) {
                return true;
            }
        }
        for (uint i = 0u; i < sphere_count(); ++i) {
            float t;
            if (intersect_sphere(ray, load_sphere(i), t_max, t)) {
                return true;
            }
        }
    }
    return false;
}

bool any_hit(Ray ray, float t_max) {
    if (any_hit_analytic(ray, t_max)) {
        return true;
    }
    Hit hit = hit_none(t_max);
    return walk_single(ray, hit, true);
}

#ifdef KERNEL_TRACE
// Packets: TRACE_PACKET rays of one invocation walk the tree as one, each node's children
// tested against every ray of the packet and entered where any ray meets them; each
// triangle is tested against every ray. lavapipe runs an invocation's vectors component
// by component, so a packet costs the sum of its rays' box and triangle tests, but the
// node and triangle fetches, the stack and the loop's control are paid once for the
// packet. For coherent rays (neighbouring pixels' camera or shadow rays) only.

// The hit mask of node n's children (as intersect_children) met by any ray of the packet
// within its own (0, t_max).
uint intersect_children_packet(GpuWideNode n, Ray rays[TRACE_PACKET], vec3 inv_dirs[TRACE_PACKET], uint octant,
                               float t_max[TRACE_PACKET]) {
    uvec3 e = (uvec3(n.e_imask, n.e_imask >> 8u, n.e_imask >> 16u) & 0xffu) << 23u;
    vec3 ef = uintBitsToFloat(e);
    vec3 scale[TRACE_PACKET];
    vec3 shift[TRACE_PACKET];
    [[unroll]] for (uint k = 0u; k < TRACE_PACKET; ++k) {
        scale[k] = ef * inv_dirs[k];
        shift[k] = (n.p - rays[k].origin) * inv_dirs[k];
    }
    uint hit_mask = 0u;
    [[unroll]] for (uint c = 0u; c < 8u; ++c) {
        uint meta = byte_of(n.meta, c);
        if (meta == 0u) {
            continue;
        }
        vec3 lo;
        vec3 hi;
        child_box(n, c, lo, hi);
        bool met = false;
        [[unroll]] for (uint k = 0u; k < TRACE_PACKET; ++k) {
            // Every ray's test, not short-circuited: branches would cost more than the test.
            bool meets = meets_child(lo, hi, scale[k], shift[k], t_max[k]);
            met = met || meets;
        }
        if (met) {
            hit_mask |= child_hit_bits(meta, octant);
        }
    }
    return hit_mask;
}

// visit_node for a packet: the groups of node `child`'s children and triangles that any
// ray of the packet meets within its own (0, t_max).
void visit_node_packet(uint child, Ray rays[TRACE_PACKET], vec3 inv_dirs[TRACE_PACKET], uint octant,
                       float t_max[TRACE_PACKET], out uvec2 node_group, out uvec2 triangle_group) {
    GpuWideNode n = load_node(child);
    uint hit_mask = intersect_children_packet(n, rays, inv_dirs, octant, t_max);
    node_group = uvec2(n.child_base, (hit_mask & 0xff000000u) | (n.e_imask >> 24u));
    triangle_group = uvec2(n.primitive_base, hit_mask & 0x00ffffffu);
}

// Triangle `slot` against every ray of a packet: for closest hits (any_hit false), each
// ray's hit and t_max take it where it is nearer; for any hits (any_hit true), the rays it
// blocks join `blocked`, their t_max becoming -1, which no box or triangle meets.
void test_packet(uint slot, Ray rays[TRACE_PACKET], Shear shears[TRACE_PACKET], inout float t_max[TRACE_PACKET],
                 inout Hit hits[TRACE_PACKET], inout uint blocked, bool any_hit) {
    GpuTriangle tri = load_triangle(slot);
    [[unroll]] for (uint k = 0u; k < TRACE_PACKET; ++k) {
        vec3 tuv;
        if (intersect_triangle(rays[k], shears[k], tri, t_max[k], tuv)) {
            if (any_hit) {
                blocked |= 1u << k;
                t_max[k] = -1.0;
            } else {
                t_max[k] = tuv.x;
                hits[k] = Hit(tuv.x, HIT_TRIANGLE, slot, tuv.y, tuv.z);
            }
        }
    }
}

// The walk of a packet's rays through the tree, for its closest hits (any_hit false:
// hits[k] and t_max[k] take each nearer triangle) or for the rays a triangle blocks
// (any_hit true: bits added to `blocked`, the rays already blocked, whose t_max must be -1;
// a ray found blocked leaves the walk, its t_max becoming -1, which no box or triangle
// meets, and the walk ends when every ray is blocked). The callers pass any_hit as a
// constant, so each inlined copy keeps only its own query's code.
uint walk_packet(Ray rays[TRACE_PACKET], inout float t_max[TRACE_PACKET], inout Hit hits[TRACE_PACKET],
                 uint blocked, bool any_hit) {
    uint all_rays = (1u << TRACE_PACKET) - 1u;
    if (not_inlined(frame.node_count) == 0u || blocked == all_rays) {
        return blocked;
    }
    vec3 inv_dirs[TRACE_PACKET];
    Shear shears[TRACE_PACKET];
    bool meets = false;
    [[unroll]] for (uint k = 0u; k < TRACE_PACKET; ++k) {
        inv_dirs[k] = safe_inverse(rays[k].direction);
        shears[k] = shear_of(rays[k].direction);
        meets = meets || meets_root(rays[k].origin, inv_dirs[k], t_max[k]);
    }
    if (!meets) {
        return blocked;
    }
    // The first ray's octant orders every node's children (the callers walk a packet
    // only where its rays share it; another order would cost visits, not hits).
    uint octant = octant_inverse(rays[0].direction);
    uvec2 stack[STACK_SIZE];
    uint stack_size = 0u;
    uvec2 node_group = ROOT_GROUP;
#define WALK_VISIT(child) visit_node_packet(child, rays, inv_dirs, octant, t_max, node_group, triangle_group)
#define WALK_TEST(slot) test_packet(slot, rays, shears, t_max, hits, blocked, any_hit); \
    if (any_hit && blocked == all_rays) { return blocked; }
#define WALK_DONE return blocked
    WALK_WIDE_TREE(octant)
#undef WALK_VISIT
#undef WALK_TEST
#undef WALK_DONE
}

// The closest hits of a packet's rays with the tree's triangles, each within (0, hits[k].t).
void traverse_closest_packet(Ray rays[TRACE_PACKET], inout Hit hits[TRACE_PACKET]) {
    float t_max[TRACE_PACKET];
    [[unroll]] for (uint k = 0u; k < TRACE_PACKET; ++k) {
        t_max[k] = hits[k].t;
    }
    walk_packet(rays, t_max, hits, 0u, false);
}

// The rays of a packet blocked by a triangle of the tree within (0, t_max[k]), as bits
// added to `blocked`, the rays already blocked (whose t_max must be -1).
uint traverse_any_packet(Ray rays[TRACE_PACKET], float t_max[TRACE_PACKET], uint blocked) {
    Hit unused[TRACE_PACKET];
    return walk_packet(rays, t_max, unused, blocked, true);
}
#endif
