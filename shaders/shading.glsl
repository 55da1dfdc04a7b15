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

struct Attributes {
    vec2 uv0;
    vec2 uv1;
    vec4 color;
    vec4 tangent;
};

Attributes attributes_at(uint i0, uint i1, uint i2, float u, float v) {
    float w = 1.0 - u - v;
    GpuVertex a = load_vertex(i0);
    GpuVertex b = load_vertex(i1);
    GpuVertex c = load_vertex(i2);
    vec2 uv0 = w * vec2(a.u, a.v) + u * vec2(b.u, b.v) + v * vec2(c.u, c.v);
    if (frame.vertex_attributes == 0u) {
        return Attributes(uv0, vec2(0.0), vec4(1.0), vec4(0.0));
    }
    GpuVertexAttributes aa = load_vertex_attributes(i0);
    GpuVertexAttributes ba = load_vertex_attributes(i1);
    GpuVertexAttributes ca = load_vertex_attributes(i2);
    return Attributes(uv0, w * vec2(aa.u1, aa.v1) + u * vec2(ba.u1, ba.v1) + v * vec2(ca.u1, ca.v1),
                      w * aa.color + u * ba.color + v * ca.color, w * aa.tangent + u * ba.tangent + v * ca.tangent);
}

// The texture in `slot` of `maps` at the attributes' coordinates; `found` false for an empty slot.
vec4 sample_slot(GpuMaterialMaps maps, uint slot, Attributes attributes, out bool found) {
    GpuTextureSlot texture_slot = load_texture_slot(maps.first_slot + slot);
    found = texture_slot.texture != NO_TEXTURE;
    if (!found) {
        return vec4(1.0);
    }
    return sample_texture(load_texture(texture_slot.texture), slot_uv(texture_slot, attributes.uv0, attributes.uv1));
}

float hit_coverage(Hit hit, GpuMaterial material) {
    if (material.maps == NO_MAPS) {
        return 1.0;
    }
    GpuMaterialMaps maps = load_material_maps(material.maps);
    if (hit.kind != HIT_TRIANGLE) {
        return maps.alpha;
    }
    GpuTriangle tri = load_triangle(hit.index);
    GpuTriangleIndices ti = load_triangle_indices(tri.scene_index);
    Attributes attributes = attributes_at(ti.vertices[0], ti.vertices[1], ti.vertices[2], hit.u, hit.v);
    bool found;
    vec4 base = sample_slot(maps, SLOT_BASE_COLOR, attributes, found);
    return maps.alpha * base.a * attributes.color.a;
}

vec3 oriented_face_normal(GpuTriangle tri) {
    GpuTriangleIndices ti = load_triangle_indices(tri.scene_index);
    vec3 face_normal = normalize(cross(tri.v1 - tri.v0, tri.v2 - tri.v0));
    vec3 normal_sum = load_vertex(ti.vertices[0]).normal + load_vertex(ti.vertices[1]).normal
                    + load_vertex(ti.vertices[2]).normal;
    return dot(face_normal, normal_sum) < 0.0 ? -face_normal : face_normal;
}

vec3 hit_transmittance(Hit hit) {
    GpuMaterial material = load_material(hit_material(hit));
    if (material.alpha_mode == ALPHA_OPAQUE) {
        return material.transparency;
    }
    float coverage = hit_coverage(hit, material);
    if (material.alpha_mode == ALPHA_MASK) {
        return coverage < load_material_maps(material.maps).alpha_cutoff ? vec3(1.0) : material.transparency;
    }
    return vec3(1.0 - coverage) + coverage * material.transparency;
}

bool is_see_through(vec3 direction, Hit hit, bool cull_back_faces) {
    if (hit.kind != HIT_TRIANGLE) {
        return false;
    }
    GpuTriangle tri = load_triangle(hit.index);
    GpuMaterial material = load_material(tri.material);
    if (cull_back_faces && material.double_sided == 0u && dot(oriented_face_normal(tri), direction) > 0.0) {
        return true;
    }
    return material.alpha_mode == ALPHA_MASK
        && hit_coverage(hit, material) < load_material_maps(material.maps).alpha_cutoff;
}

Hit first_seen(Ray ray, Hit hit, float t_max, bool cull_back_faces) {
    if (not_inlined(frame.see_through) == 0u) {
        return hit;
    }
    vec3 d = ray.direction;
    Hit current = hit;
    vec3 origin = ray.origin;
    float travelled = 0.0;
    for (uint k = 0u; k < MAX_SKIPPED_SURFACES; ++k) {
        if (current.kind == HIT_NONE || !is_see_through(d, current, cull_back_faces)) {
            break;
        }
        vec3 p = origin + current.t * d;
        float step = shadow_offset(p);
        origin = p + step * d;
        travelled += current.t + step;
        current = closest_hit(Ray(origin, d), t_max - travelled);
    }
    if (current.kind != HIT_NONE) {
        current.t += travelled;
    }
    return current;
}

vec3 background(vec3 d) {
    if (frame.environment == NO_TEXTURE) {
        return frame.background;
    }
    vec2 uv = environment_uv(d, frame.environment_sin, frame.environment_cos);
    return sample_texture(load_texture(frame.environment), uv).rgb * frame.environment_intensity;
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
        transmittance *= hit_transmittance(hit);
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
    GpuMaterial terms;
    bool has_color;
    vec3 color;
    vec3 tint;
    float coverage;
    uint seed_key;
};

void pbr_terms(inout GpuMaterial terms, vec3 base, float metallic, float roughness, float transmission) {
    metallic = clamp(metallic, 0.0, 1.0);
    roughness = clamp(roughness, 0.0, 1.0);
    float alpha = roughness * roughness;
    terms.shininess = alpha > 0.0 ? clamp(2.0 / (alpha * alpha) - 2.0, 0.0, 128.0) : 128.0;
    float smooth_share = 1.0 - roughness;
    terms.ambient = base;
    terms.diffuse = base * (1.0 - metallic * smooth_share);
    terms.specular = mix(vec3(0.04), base, metallic) * smooth_share;
    terms.reflectivity = base * metallic * smooth_share;
    terms.transparency = base * transmission;
}

void blend_terms(inout GpuMaterial terms, float coverage) {
    if (terms.alpha_mode != ALPHA_BLEND) {
        return;
    }
    terms.transparency = vec3(1.0 - coverage) + coverage * terms.transparency;
    terms.reflectivity = coverage * terms.reflectivity;
    terms.ior = 1.0;
    terms.fresnel = 0u;
}

// The material's terms at a triangle point; mirrors textured_terms in src/cpu/shading.rs.
GpuMaterial textured_terms(GpuMaterial material, Attributes attributes, out vec3 tint, out float coverage) {
    GpuMaterial terms = material;
    tint = attributes.color.rgb;
    float alpha = attributes.color.a;
    coverage = 1.0;
    if (!FEATURE_TEXTURES || material.maps == NO_MAPS) {
        terms.ambient *= tint;
        terms.diffuse *= tint;
        return terms;
    }
    GpuMaterialMaps maps = load_material_maps(material.maps);
    bool found;
    vec4 base = sample_slot(maps, SLOT_BASE_COLOR, attributes, found);
    tint *= base.rgb;
    alpha *= maps.alpha * base.a;
    vec4 mr = vec4(1.0);
    bool has_mr = false;
    if (maps.pbr != 0u) {
        mr = sample_slot(maps, SLOT_METALLIC_ROUGHNESS, attributes, has_mr);
        pbr_terms(terms, maps.base_color * tint, maps.metallic * mr.b, maps.roughness * mr.g, maps.transmission);
    } else {
        terms.ambient *= tint;
        terms.diffuse *= tint;
    }
    vec4 emission = sample_slot(maps, SLOT_EMISSION, attributes, found);
    if (found) {
        terms.emission *= emission.rgb;
    }
    // One sample serves an occlusion packed into the metallic-roughness texture.
    GpuTextureSlot occlusion_slot = load_texture_slot(maps.first_slot + SLOT_OCCLUSION);
    GpuTextureSlot mr_slot = load_texture_slot(maps.first_slot + SLOT_METALLIC_ROUGHNESS);
    bool packed = has_mr && occlusion_slot.texture == mr_slot.texture && occlusion_slot.tex_coord == mr_slot.tex_coord
                && occlusion_slot.row_u == mr_slot.row_u && occlusion_slot.row_v == mr_slot.row_v;
    vec4 occlusion = mr;
    found = packed;
    if (!packed) {
        occlusion = sample_slot(maps, SLOT_OCCLUSION, attributes, found);
    }
    if (found) {
        terms.ambient *= 1.0 + maps.occlusion_strength * (occlusion.r - 1.0);
    }
    coverage = material.alpha_mode == ALPHA_BLEND ? alpha : 1.0;
    blend_terms(terms, coverage);
    return terms;
}

vec3 normal_mapped(GpuMaterial material, Attributes attributes, vec3 n) {
    if (!FEATURE_TEXTURES || material.maps == NO_MAPS || attributes.tangent.w == 0.0) {
        return n;
    }
    GpuMaterialMaps maps = load_material_maps(material.maps);
    bool found;
    vec4 texel = sample_slot(maps, SLOT_NORMAL, attributes, found);
    if (!found) {
        return n;
    }
    vec3 t = normalize_or_zero(attributes.tangent.xyz - n * dot(n, attributes.tangent.xyz));
    if (t == vec3(0.0)) {
        return n;
    }
    float handedness = attributes.tangent.w < 0.0 ? -1.0 : 1.0;
    vec3 b = cross(n, t) * handedness;
    vec3 m = texel.rgb * 2.0 - vec3(1.0);
    m = vec3(m.x * maps.normal_scale, m.y * maps.normal_scale, m.z);
    vec3 mapped = t * m.x + b * m.y + n * m.z;
    float len = length(mapped);
    return len > 0.0 ? mapped * (1.0 / len) : n;
}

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
    GpuMaterial material = load_material(tri.material);
    Attributes attributes = attributes_at(i0, i1, i2, hit.u, hit.v);
    vec3 tint;
    float coverage;
    GpuMaterial terms = textured_terms(material, attributes, tint, coverage);
    Surface surface = Surface(p, front, p, toward_viewer, ray_view(ray), toward_viewer, !front, tri.material, terms,
                              false, vec3(0.0), tint, coverage, SEED_FROM_PIXEL);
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
        vec3 n = normal_mapped(material, attributes, normalize_or_zero(interpolated));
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
    GpuMaterial terms = load_material(material);
    float coverage = terms.alpha_mode == ALPHA_BLEND ? load_material_maps(terms.maps).alpha : 1.0;
    blend_terms(terms, coverage);
    return Surface(p, entering, p, n, v, n, !entering, material, terms, false, vec3(0.0), vec3(1.0), coverage,
                   SEED_FROM_PIXEL);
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
        return s.color * s.tint * s.coverage;
    }
    uint seed = s.seed_key == SEED_FROM_PIXEL ? node_seed : s.seed_key;
    vec3 n = (s.back_face && frame.two_side == 0u) ? -s.n : s.n;
    return s.coverage * illuminate(s.p, n, s.v, s.offset_normal, s.terms, seed);
}

float camera_t_max(Ray ray) {
    if (frame.far == INFINITY) {
        return INFINITY;
    }
    return (frame.far - frame.near) / dot(ray.direction, frame.forward);
}

vec3 trace(Ray camera_ray, uint pixel, uint sample_index) {
    float camera_far = camera_t_max(camera_ray);
    if (!FEATURE_WHITTED) {
        // No material reflects or refracts: the camera ray's hit is all there is, and
        // the ray stack below is not compiled in.
        Hit hit = first_seen(camera_ray, closest_hit(camera_ray, camera_far), camera_far, true);
        if (hit.kind == HIT_NONE) {
            return background(camera_ray.direction);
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
        bool camera = node == 1u;
        float t_max = camera ? camera_far : INFINITY;
        Hit hit = first_seen(ray, closest_hit(ray, t_max), t_max, camera);
        if (hit.kind == HIT_NONE) {
            color += pending.weight * background(ray.direction);
            continue;
        }
        Surface s;
        color += pending.weight * local_color(ray, hit, node_seed, s);
        if (pending.depth >= not_inlined(frame.max_depth)) {
            continue;
        }
        GpuMaterial material = s.terms;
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
    float t_max = camera_t_max(ray);
    Hit hit = first_seen(ray, closest_hit(ray, t_max), t_max, true);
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
        return s.terms.diffuse;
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
