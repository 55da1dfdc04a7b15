#include "texture.glsl"
#include "sampling.glsl"

// The illumination model and the three shading modes. Mirrors src/cpu/shading.rs function by
// function; see its module documentation for the formula.

const float SHADOW_EPSILON = 1e-4;

float pow_gl(float x, float n) {
    if (n == 0.0) {
        return 1.0;
    }
    if (x <= 0.0) {
        return 0.0;
    }
    return pow(x, n);
}

float shadow_offset(vec3 p) {
    vec3 a = abs(p);
    return SHADOW_EPSILON * (1.0 + max(max(a.x, a.y), a.z));
}

// Direction to the light, distance to it, and attenuation times spot factor at p.
void light_geometry(GpuLight light, vec3 p, out vec3 l, out float distance_to_light, out float factor) {
    if (light.kind == LIGHT_GL_DIRECTIONAL) {
        l = light.position;
        distance_to_light = INFINITY;
        factor = 1.0;
        return;
    }
    vec3 to_light = light.position - p;
    float distance = length(to_light);
    l = to_light / distance;
    distance_to_light = distance;
    if (light.kind == LIGHT_GL_POSITIONAL) {
        float attenuation = 1.0 / (light.constant_attenuation + light.linear_attenuation * distance
                                   + light.quadratic_attenuation * distance * distance);
        float spot;
        if (light.spot_cutoff_is_180 != 0u) {
            spot = 1.0;
        } else {
            float cos_angle = dot(-l, light.spot_direction);
            spot = cos_angle < light.spot_cos_cutoff ? 0.0 : pow_gl(max(cos_angle, 0.0), light.spot_exponent);
        }
        factor = attenuation * spot;
    } else {
        float attenuation = 1.0 / max(distance * distance, 1e-8);
        if (light.range > 0.0) {
            float ratio = distance / light.range;
            float window = clamp(1.0 - ratio * ratio * ratio * ratio, 0.0, 1.0);
            attenuation *= window * window;
        }
        if (light.kind == LIGHT_GLTF_SPOT) {
            float cos_angle = dot(light.spot_direction, -l);
            float a = clamp(cos_angle * light.cone_scale + light.cone_offset, 0.0, 1.0);
            attenuation *= a * a;
        }
        factor = attenuation;
    }
}

void orthonormal_basis(vec3 n, out vec3 u, out vec3 v) {
    float sign_z = n.z >= 0.0 ? 1.0 : -1.0;
    float a = -1.0 / (sign_z + n.z);
    float b = n.x * n.y * a;
    u = vec3(1.0 + sign_z * n.x * n.x * a, sign_z * b, -sign_z * n.x);
    v = vec3(b, sign_z + n.y * n.y * a, -n.y);
}

// light_geometry for one sample of a light: a stratified point on an area light carrying
// 1/samples of it. Mirrors light_sample in src/cpu/shading.rs.
void light_sample(GpuLight light, uint light_index, vec3 p, uint seed, uint sample_index, out vec3 l,
                  out float distance_to_light, out float factor) {
    if (!FEATURE_AREA_LIGHTS || (light.kind != LIGHT_AREA_RECT && light.kind != LIGHT_AREA_SPHERE)) {
        light_geometry(light, p, l, distance_to_light, factor);
        return;
    }
    uint columns = ceil_sqrt(light.samples);
    uint rows = (light.samples + columns - 1u) / columns;
    float a = (float(sample_index % columns) + light_random(seed, light_index, sample_index, 0u)) / float(columns);
    float b = (float(sample_index / columns) + light_random(seed, light_index, sample_index, 1u)) / float(rows);
    vec3 q;
    if (light.kind == LIGHT_AREA_RECT) {
        q = light.position + a * light.area_u + b * light.area_v;
    } else {
        vec3 to_point = p - light.position;
        float len = length(to_point);
        vec3 w = len > 0.0 ? to_point * (1.0 / len) : vec3(0.0, 0.0, 1.0);
        vec3 u;
        vec3 v;
        orthonormal_basis(w, u, v);
        float angle = 6.2831853071795864 * a;
        q = light.position + light.radius * sqrt(b) * (cos(angle) * u + sin(angle) * v);
    }
    vec3 to_light = q - p;
    float distance = length(to_light);
    l = to_light / distance;
    distance_to_light = distance;
    float attenuation = 1.0 / (light.constant_attenuation + light.linear_attenuation * distance
                               + light.quadratic_attenuation * distance * distance);
    factor = attenuation / float(light.samples);
}

vec3 normalize_or_zero(vec3 v) {
    float len = length(v);
    return len > 0.0 ? v * (1.0 / len) : vec3(0.0);
}

float specular_base(uint model, vec3 n, vec3 l, vec3 v) {
    if (model == SPECULAR_BLINN) {
        vec3 h = normalize_or_zero(l + v);
        return max(dot(n, h), 0.0);
    }
    vec3 r = 2.0 * dot(n, l) * n - l;
    return max(dot(r, v), 0.0);
}

float max_component(vec3 v) {
    return max(max(v.x, v.y), v.z);
}

uint hit_material(Hit hit) {
    if (FEATURE_ANALYTIC && hit.kind == HIT_SPHERE) {
        return load_sphere(hit.index).material;
    }
    if (FEATURE_ANALYTIC && hit.kind == HIT_PLANE) {
        return load_plane(hit.index).material;
    }
    return load_triangle(hit.index).material;
}

vec3 shadow_transmittance(Ray ray, float t_max) {
    // Most shadow rays reach their light, which an any-hit query tells exactly (it tests
    // the same primitives over the same interval as the closest hits below) and sooner.
    if (!any_hit(ray, t_max)) {
        return vec3(1.0);
    }
    if (!FEATURE_TRANSPARENT_SHADOWS || not_inlined(frame.transparent_shadows) == 0u) {
        return vec3(0.0);
    }
    vec3 transmittance = vec3(1.0);
    float remaining = t_max;
    for (uint layer = 0u; layer < MAX_SHADOW_LAYERS; ++layer) {
        Hit hit = closest_hit(ray, remaining);
        if (hit.kind == HIT_NONE) {
            return transmittance;
        }
        transmittance *= load_material(hit_material(hit)).transparency;
        if (max_component(transmittance) <= 0.0) {
            return vec3(0.0);
        }
        vec3 p = ray.origin + hit.t * ray.direction;
        float step = shadow_offset(p);
        ray.origin = p + step * ray.direction;
        remaining -= hit.t + step;
    }
    return vec3(0.0);
}

vec3 illuminate(vec3 p, vec3 n, vec3 v, vec3 offset_normal, GpuMaterial material, uint seed) {
    vec3 color = material.emission + material.ambient * frame.global_ambient;
    vec3 shadow_origin = p + offset_normal * shadow_offset(p);
    for (uint i = 0u; i < not_inlined(frame.light_count); ++i) {
      GpuLight light = load_light(i);
      uint samples = FEATURE_AREA_LIGHTS ? light.samples : 1u;
      for (uint sample_index = 0u; sample_index < samples; ++sample_index) {
        vec3 l;
        float distance_to_light;
        float factor;
        light_sample(light, i, p, seed, sample_index, l, distance_to_light, factor);
        if (factor <= 0.0) {
            continue;
        }
        vec3 term = material.ambient * light.ambient;
        float n_dot_l = dot(n, l);
        if (n_dot_l > 0.0) {
            vec3 visibility = not_inlined(frame.shadows) == 0u
                ? vec3(1.0)
                : shadow_transmittance(Ray(shadow_origin, l), distance_to_light);
            if (max(max(visibility.x, visibility.y), visibility.z) > 0.0) {
                float spec = pow_gl(specular_base(not_inlined(frame.specular_model), n, l, v), material.shininess);
                term += visibility
                    * (n_dot_l * material.diffuse * light.diffuse + spec * material.specular * light.specular);
            }
        }
        color += factor * term;
      }
    }
    return color;
}

vec3 view_direction(vec3 p) {
    if (not_inlined(frame.projection) == PROJECTION_ORTHOGRAPHIC || frame.local_viewer == 0u) {
        return -frame.forward;
    }
    return normalize(frame.eye - p);
}

vec3 ray_view(Ray ray) {
    return frame.local_viewer == 0u ? -frame.forward : -ray.direction;
}

struct Surface {
    vec3 hit_point;
    bool entering;
    vec3 p;
    vec3 n;
    vec3 v;
    vec3 offset_normal;
    bool back_face;
    uint material;
    bool has_color;
    vec3 color;
    vec3 tint;
    uint seed_key;
};

Surface triangle_surface(Ray ray, Hit hit, vec3 p, bool skip_gouraud) {
    GpuTriangle tri = load_triangle(hit.index);
    GpuTriangleIndices ti = load_triangle_indices(tri.scene_index);
    uint i0 = ti.vertices[0];
    uint i1 = ti.vertices[1];
    uint i2 = ti.vertices[2];
    GpuVertex a = load_vertex(i0);
    GpuVertex b = load_vertex(i1);
    GpuVertex c = load_vertex(i2);
    vec3 face_normal = normalize(cross(tri.v1 - tri.v0, tri.v2 - tri.v0));
    vec3 normal_sum = a.normal + b.normal + c.normal;
    if (dot(face_normal, normal_sum) < 0.0) {
        face_normal = -face_normal;
    }
    bool front = dot(face_normal, ray.direction) <= 0.0;
    vec3 toward_viewer = front ? face_normal : -face_normal;
    float w = 1.0 - hit.u - hit.v;
    Surface surface = Surface(p, front, p, toward_viewer, ray_view(ray), toward_viewer, !front, tri.material, false,
                              vec3(0.0), vec3(1.0), SEED_FROM_PIXEL);
    uint texture_index = load_material(tri.material).texture;
    if (FEATURE_TEXTURES && texture_index != NO_TEXTURE) {
        vec2 uv = w * vec2(a.u, a.v) + hit.u * vec2(b.u, b.v) + hit.v * vec2(c.u, c.v);
        surface.tint = sample_texture(load_texture(texture_index), uv);
    }
    if (tri.shading == SHADING_FLAT) {
        vec3 tri_centroid = (tri.v0 + tri.v1 + tri.v2) / 3.0;
        vec3 v = view_direction(tri_centroid);
        bool facing = dot(face_normal, v) >= 0.0;
        vec3 n = facing ? face_normal : -face_normal;
        surface.p = tri_centroid;
        surface.n = n;
        surface.v = v;
        surface.offset_normal = n;
        surface.back_face = !facing;
        surface.seed_key = triangle_seed(tri.scene_index);
    } else if (FEATURE_GOURAUD && tri.shading == SHADING_GOURAUD && !skip_gouraud) {
        uint side = (front || frame.two_side == 0u) ? 0u : 1u;
        surface.has_color = true;
        surface.color = w * vertex_colors[2u * i0 + side].rgb + hit.u * vertex_colors[2u * i1 + side].rgb
                      + hit.v * vertex_colors[2u * i2 + side].rgb;
    } else {
        vec3 interpolated = w * a.normal + hit.u * b.normal + hit.v * c.normal;
        vec3 n = normalize_or_zero(interpolated);
        surface.n = front ? n : -n;
    }
    return surface;
}

Surface surface_at(Ray ray, Hit hit, bool skip_gouraud) {
    vec3 p = ray.origin + hit.t * ray.direction;
    vec3 v = ray_view(ray);
    vec3 n;
    uint material;
    if (FEATURE_ANALYTIC && hit.kind == HIT_SPHERE) {
        GpuSphere sphere = load_sphere(hit.index);
        n = (p - sphere.center) / sphere.radius;
        material = sphere.material;
    } else if (FEATURE_ANALYTIC && hit.kind == HIT_PLANE) {
        GpuPlane plane = load_plane(hit.index);
        n = plane.normal;
        material = plane.material;
    } else {
        return triangle_surface(ray, hit, p, skip_gouraud);
    }
    bool entering = dot(n, ray.direction) <= 0.0;
    n = entering ? n : -n;
    return Surface(p, entering, p, n, v, n, !entering, material, false, vec3(0.0), vec3(1.0), SEED_FROM_PIXEL);
}

const float MIN_RAY_WEIGHT = 0.5 / 255.0;

struct PendingRay {
    Ray ray;
    vec3 weight;
    uint depth;
};

// Weights of the reflected and refracted rays and the refracted direction (has_refracted
// false on total internal reflection). Mirrors split_weights in src/cpu/shading.rs.
void split_weights(GpuMaterial material, vec3 n, vec3 d, bool entering, out vec3 reflected_weight,
                   out vec3 refracted_weight, out vec3 refracted, out bool has_refracted) {
    float cos_i = max(-dot(n, d), 0.0);
    float eta = entering ? 1.0 / material.ior : material.ior;
    float k = 1.0 - eta * eta * (1.0 - cos_i * cos_i);
    refracted = vec3(0.0);
    if (k < 0.0) {
        reflected_weight = material.reflectivity + material.transparency;
        refracted_weight = vec3(0.0);
        has_refracted = false;
        return;
    }
    has_refracted = true;
    float cos_t = sqrt(k);
    refracted = eta * d + (eta * cos_i - cos_t) * n;
    if (material.fresnel == 0u) {
        reflected_weight = material.reflectivity;
        refracted_weight = material.transparency;
        return;
    }
    float r0 = (1.0 - material.ior) / (1.0 + material.ior);
    r0 = r0 * r0;
    float cos_angle = entering ? cos_i : cos_t;
    float m = 1.0 - cos_angle;
    float fresnel = r0 + (1.0 - r0) * (m * m * m * m * m);
    reflected_weight = material.reflectivity + material.transparency * fresnel;
    refracted_weight = material.transparency * (1.0 - fresnel);
}

// The Whitted ray tree of one camera ray, walked with an explicit stack (reflected ray
// first), as trace_from() in src/cpu/shading.rs walks it.
// The local model where `ray` hits `hit`, with the surface for the rays that follow.
vec3 local_color(Ray ray, Hit hit, uint node_seed, out Surface s) {
    s = surface_at(ray, hit, false);
    if (s.has_color) {
        return s.color * s.tint;
    }
    GpuMaterial textured = load_material(s.material);
    textured.ambient *= s.tint;
    textured.diffuse *= s.tint;
    uint seed = s.seed_key == SEED_FROM_PIXEL ? node_seed : s.seed_key;
    vec3 n = (s.back_face && frame.two_side == 0u) ? -s.n : s.n;
    return illuminate(s.p, n, s.v, s.offset_normal, textured, seed);
}

vec3 trace(Ray camera_ray, uint pixel, uint sample_index) {
    if (!FEATURE_WHITTED) {
        // No material reflects or refracts: the camera ray's hit is all there is, and
        // the ray stack below is not compiled in.
        Hit hit = closest_hit(camera_ray, INFINITY);
        if (hit.kind == HIT_NONE) {
            return frame.background;
        }
        Surface s;
        return local_color(camera_ray, hit, shading_seed(pixel, sample_index, 0u), s);
    }
    PendingRay stack[RAY_STACK_SIZE];
    stack[0] = PendingRay(camera_ray, vec3(1.0), 0u);
    uint stack_size = 1u;
    vec3 color = vec3(0.0);
    uint node = 0u;
    while (stack_size > 0u) {
        PendingRay pending = stack[--stack_size];
        uint node_seed = shading_seed(pixel, sample_index, node);
        node += 1u;
        Ray ray = pending.ray;
        Hit hit = closest_hit(ray, INFINITY);
        if (hit.kind == HIT_NONE) {
            color += pending.weight * frame.background;
            continue;
        }
        Surface s;
        color += pending.weight * local_color(ray, hit, node_seed, s);
        if (pending.depth >= not_inlined(frame.max_depth)) {
            continue;
        }
        GpuMaterial material = load_material(s.material);
        vec3 reflected_weight;
        vec3 refracted_weight;
        vec3 refracted;
        bool has_refracted;
        split_weights(material, s.n, ray.direction, s.entering, reflected_weight, refracted_weight, refracted,
                      has_refracted);
        vec3 offset = s.offset_normal * shadow_offset(s.hit_point);
        refracted_weight = pending.weight * refracted_weight;
        if (has_refracted && max_component(refracted_weight) >= MIN_RAY_WEIGHT) {
            stack[stack_size++] = PendingRay(Ray(s.hit_point - offset, normalize(refracted)), refracted_weight,
                                             pending.depth + 1u);
        }
        reflected_weight = pending.weight * reflected_weight;
        if (max_component(reflected_weight) >= MIN_RAY_WEIGHT) {
            vec3 d = ray.direction;
            stack[stack_size++] = PendingRay(Ray(s.hit_point + offset, normalize(d - 2.0 * dot(d, s.n) * s.n)),
                                             reflected_weight, pending.depth + 1u);
        }
    }
    return color;
}

// An output beside the image for the pixel-centre camera ray. Mirrors aov_value in
// src/cpu/shading.rs.
vec3 aov_value(Ray ray, uint aov, uint pixel) {
    Hit hit = closest_hit(ray, INFINITY);
    if (hit.kind == HIT_NONE) {
        return vec3(0.0);
    }
    if (aov == AOV_DEPTH) {
        return vec3(hit.t);
    }
    if (aov == AOV_PRIMITIVE) {
        uint index = hit.kind == HIT_TRIANGLE ? load_triangle(hit.index).scene_index : hit.index;
        return vec3(float(hit.kind), float(index), 0.0);
    }
    Surface s = surface_at(ray, hit, true);
    if (aov == AOV_NORMAL) {
        return s.n;
    }
    if (aov == AOV_ALBEDO) {
        return load_material(s.material).diffuse * s.tint;
    }
    uint seed = s.seed_key == SEED_FROM_PIXEL ? shading_seed(pixel, 0u, 0u) : s.seed_key;
    vec3 origin = s.p + s.offset_normal * shadow_offset(s.p);
    vec3 visible = vec3(0.0);
    uint count = 0u;
    for (uint i = 0u; i < not_inlined(frame.light_count); ++i) {
        GpuLight light = load_light(i);
        uint samples = FEATURE_AREA_LIGHTS ? light.samples : 1u;
        for (uint sample_index = 0u; sample_index < samples; ++sample_index) {
            vec3 l;
            float distance_to_light;
            float factor;
            light_sample(light, i, s.p, seed, sample_index, l, distance_to_light, factor);
            visible += shadow_transmittance(Ray(origin, l), distance_to_light);
            count += 1u;
        }
    }
    return count == 0u ? vec3(1.0) : visible / float(count);
}
