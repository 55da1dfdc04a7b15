// The illumination model and the three shading modes. Mirrors src/shading.rs function by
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

vec3 illuminate(vec3 p, vec3 n, vec3 v, vec3 offset_normal, GpuMaterial material) {
    vec3 color = material.emission + material.ambient * frame.global_ambient;
    vec3 shadow_origin = p + offset_normal * shadow_offset(p);
    for (uint i = 0u; i < frame.light_count; ++i) {
        GpuLight light = lights[i];
        vec3 l;
        float distance_to_light;
        float factor;
        light_geometry(light, p, l, distance_to_light, factor);
        if (factor <= 0.0) {
            continue;
        }
        vec3 term = material.ambient * light.ambient;
        float n_dot_l = dot(n, l);
        if (n_dot_l > 0.0) {
            bool visible = frame.shadows == 0u || !any_hit(Ray(shadow_origin, l), distance_to_light);
            if (visible) {
                float spec = pow_gl(specular_base(frame.specular_model, n, l, v), material.shininess);
                term += n_dot_l * material.diffuse * light.diffuse + spec * material.specular * light.specular;
            }
        }
        color += factor * term;
    }
    return color;
}

vec3 view_direction(vec3 p) {
    if (frame.projection == PROJECTION_ORTHOGRAPHIC) {
        return -frame.forward;
    }
    return normalize(frame.eye - p);
}

struct Surface {
    vec3 p;
    vec3 n;
    vec3 v;
    vec3 offset_normal;
    uint material;
    bool has_color;
    vec3 color;
};

Surface triangle_surface(Ray ray, Hit hit, vec3 p) {
    GpuTriangle tri = triangles[hit.index];
    GpuTriangleIndices ti = triangle_indices[tri.scene_index];
    uint i0 = ti.vertices[0];
    uint i1 = ti.vertices[1];
    uint i2 = ti.vertices[2];
    GpuVertex a = vertices[i0];
    GpuVertex b = vertices[i1];
    GpuVertex c = vertices[i2];
    vec3 face_normal = normalize(cross(tri.v1 - tri.v0, tri.v2 - tri.v0));
    vec3 normal_sum = a.normal + b.normal + c.normal;
    if (dot(face_normal, normal_sum) < 0.0) {
        face_normal = -face_normal;
    }
    bool front = dot(face_normal, ray.direction) <= 0.0;
    vec3 toward_viewer = front ? face_normal : -face_normal;
    float w = 1.0 - hit.u - hit.v;
    Surface surface = Surface(p, toward_viewer, -ray.direction, toward_viewer, tri.material, false, vec3(0.0));
    if (tri.shading == SHADING_FLAT) {
        vec3 tri_centroid = (tri.v0 + tri.v1 + tri.v2) / 3.0;
        vec3 v = view_direction(tri_centroid);
        vec3 n = dot(face_normal, v) >= 0.0 ? face_normal : -face_normal;
        surface.p = tri_centroid;
        surface.n = n;
        surface.v = v;
        surface.offset_normal = n;
    } else if (tri.shading == SHADING_GOURAUD) {
        uint side = front ? 0u : 1u;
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

Surface surface_at(Ray ray, Hit hit) {
    vec3 p = ray.origin + hit.t * ray.direction;
    vec3 v = -ray.direction;
    vec3 n;
    uint material;
    if (hit.kind == HIT_SPHERE) {
        GpuSphere sphere = spheres[hit.index];
        n = (p - sphere.center) / sphere.radius;
        material = sphere.material;
    } else if (hit.kind == HIT_PLANE) {
        GpuPlane plane = planes[hit.index];
        n = plane.normal;
        material = plane.material;
    } else {
        return triangle_surface(ray, hit, p);
    }
    if (dot(n, ray.direction) > 0.0) {
        n = -n;
    }
    return Surface(p, n, v, n, material, false, vec3(0.0));
}

vec3 shade_hit(Ray ray, Hit hit) {
    Surface s = surface_at(ray, hit);
    if (s.has_color) {
        return s.color;
    }
    return illuminate(s.p, s.n, s.v, s.offset_normal, materials[s.material]);
}
