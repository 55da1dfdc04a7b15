// Ray queries: closest hit and any hit against planes, spheres and the BVH's triangles.
// Mirrors src/cpu/traverse.rs function by function.

const uint HIT_NONE = 0u;
const uint HIT_TRIANGLE = 1u;
const uint HIT_SPHERE = 2u;
const uint HIT_PLANE = 3u;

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

float intersect_aabb(vec3 origin, vec3 inv_dir, GpuBvhNode node, float t_max) {
    vec3 t0 = (node.aabb_min - origin) * inv_dir;
    vec3 t1 = (node.aabb_max - origin) * inv_dir;
    vec3 lo = min_of(t0, t1);
    vec3 hi = max_of(t0, t1);
    float t_near = max_of(max_of(max_of(lo.x, lo.y), lo.z), 0.0);
    float t_far = min_of(min_of(min_of(hi.x, hi.y), hi.z), t_max);
    return t_near <= t_far ? t_near : INFINITY;
}

// Möller–Trumbore, both faces. Returns true with (t, u, v) on a hit at 0 < t < t_max.
bool intersect_triangle(Ray ray, GpuTriangle tri, float t_max, out vec3 tuv) {
    tuv = vec3(0.0);
    vec3 e1 = tri.v1 - tri.v0;
    vec3 e2 = tri.v2 - tri.v0;
    vec3 p = cross(ray.direction, e2);
    float det = dot(e1, p);
    if (det == 0.0) {
        return false;
    }
    float inv_det = 1.0 / det;
    vec3 s = ray.origin - tri.v0;
    float u = dot(s, p) * inv_det;
    if (!(u >= 0.0 && u <= 1.0)) {
        return false;
    }
    vec3 q = cross(s, e1);
    float v = dot(ray.direction, q) * inv_det;
    if (v < 0.0 || u + v > 1.0) {
        return false;
    }
    float t = dot(e2, q) * inv_det;
    tuv = vec3(t, u, v);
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

// Both traversals are "while-while" (Aila and Laine, "Understanding the Efficiency of
// Ray Traversal on GPUs", HPG 2009): an inner loop walks inner nodes until it reaches a
// leaf, then the leaf's triangles are tested. The visiting order is that of the CPU's
// single loop; the split only keeps the SIMD lanes of a batch in the same phase.
void traverse_closest(Ray ray, inout Hit hit) {
    if (not_inlined(frame.node_count) == 0u) {
        return;
    }
    vec3 inv_dir = safe_inverse(ray.direction);
    if (intersect_aabb(ray.origin, inv_dir, load_node(0), hit.t) == INFINITY) {
        return;
    }
    uint stack[STACK_SIZE];
    uint stack_size = 0u;
    uint current = 0u;
    for (;;) {
        GpuBvhNode node = load_node(current);
        bool exhausted = false;
        while (node.count == 0u) {
            uint left = node.first;
            uint right = node.first + 1u;
            float t_left = intersect_aabb(ray.origin, inv_dir, load_node(left), hit.t);
            float t_right = intersect_aabb(ray.origin, inv_dir, load_node(right), hit.t);
            if (t_left == INFINITY && t_right == INFINITY) {
                if (stack_size == 0u) {
                    exhausted = true;
                    break;
                }
                current = stack[--stack_size];
            } else if (t_left == INFINITY) {
                current = right;
            } else if (t_right == INFINITY) {
                current = left;
            } else if (t_left <= t_right) {
                stack[stack_size++] = right;
                current = left;
            } else {
                stack[stack_size++] = left;
                current = right;
            }
            node = load_node(current);
        }
        if (exhausted) {
            return;
        }
        for (uint i = node.first; i < node.first + node.count; ++i) {
            vec3 tuv;
            if (intersect_triangle(ray, load_triangle(i), hit.t, tuv)) {
                hit = Hit(tuv.x, HIT_TRIANGLE, i, tuv.y, tuv.z);
            }
        }
        if (stack_size == 0u) {
            return;
        }
        current = stack[--stack_size];
    }
}

bool traverse_any(Ray ray, float t_max) {
    if (not_inlined(frame.node_count) == 0u) {
        return false;
    }
    vec3 inv_dir = safe_inverse(ray.direction);
    if (intersect_aabb(ray.origin, inv_dir, load_node(0), t_max) == INFINITY) {
        return false;
    }
    uint stack[STACK_SIZE];
    uint stack_size = 0u;
    uint current = 0u;
    for (;;) {
        GpuBvhNode node = load_node(current);
        bool exhausted = false;
        while (node.count == 0u) {
            uint left = node.first;
            uint right = node.first + 1u;
            bool hit_left = intersect_aabb(ray.origin, inv_dir, load_node(left), t_max) != INFINITY;
            bool hit_right = intersect_aabb(ray.origin, inv_dir, load_node(right), t_max) != INFINITY;
            if (hit_left || hit_right) {
                current = hit_left ? left : right;
                if (hit_left && hit_right) {
                    stack[stack_size++] = right;
                }
            } else {
                if (stack_size == 0u) {
                    exhausted = true;
                    break;
                }
                current = stack[--stack_size];
            }
            node = load_node(current);
        }
        if (exhausted) {
            return false;
        }
        for (uint i = node.first; i < node.first + node.count; ++i) {
            vec3 tuv;
            if (intersect_triangle(ray, load_triangle(i), t_max, tuv)) {
                return true;
            }
        }
        if (stack_size == 0u) {
            return false;
        }
        current = stack[--stack_size];
    }
}

Hit closest_hit(Ray ray, float t_max) {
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
    traverse_closest(ray, hit);
    return hit;
}

bool any_hit(Ray ray, float t_max) {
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
    return traverse_any(ray, t_max);
}
