// Structs and buffers shared by every kernel. Each struct matches its namesake in
// src/layout.rs field by field (tests/layout.rs checks the offsets); binding numbers and
// constants come from src/layout.rs as macro definitions.

struct GpuBvhNode {
    vec3 aabb_min;
    uint first;
    vec3 aabb_max;
    uint count;
};

struct GpuTriangle {
    vec3 v0;
    uint scene_index;
    vec3 v1;
    uint material;
    vec3 v2;
    uint shading;
};

struct GpuTriangleIndices {
    uint vertices[3];
};

struct GpuVertex {
    vec3 position;
    float u;
    vec3 normal;
    float v;
};

struct GpuMaterial {
    vec3 ambient;
    float shininess;
    vec3 diffuse;
    float ior;
    vec3 specular;
    uint fresnel;
    vec3 emission;
    uint texture;
    vec3 reflectivity;
    uint _pad1;
    vec3 transparency;
    uint _pad2;
};

struct GpuLight {
    vec3 position;
    uint kind;
    vec3 ambient;
    float constant_attenuation;
    vec3 diffuse;
    float linear_attenuation;
    vec3 specular;
    float quadratic_attenuation;
    vec3 spot_direction;
    float spot_cos_cutoff;
    float spot_exponent;
    float range;
    float cone_scale;
    float cone_offset;
    uint spot_cutoff_is_180;
    uint _pad[3];
    vec3 area_u;
    uint samples;
    vec3 area_v;
    float radius;
};

struct GpuTexture {
    uint first_texel;
    uint width;
    uint height;
    uint wrap_s;
    uint wrap_t;
    uint _pad[3];
};

struct GpuSphere {
    vec3 center;
    float radius;
    uint material;
    uint _pad[3];
};

struct GpuPlane {
    vec3 normal;
    float d;
    uint material;
    uint _pad[3];
};

layout(set = 0, binding = BINDING_FRAME, std140) uniform FrameBlock {
    vec3 eye;
    uint projection;
    vec3 forward;
    uint width;
    vec3 right;
    uint height;
    vec3 up;
    uint spp;
    vec3 global_ambient;
    uint shadows;
    vec3 background;
    uint specular_model;
    uint light_count;
    uint sphere_count;
    uint plane_count;
    uint node_count;
    uint vertex_count;
    uint max_depth;
    uint transparent_shadows;
    uint _pad;
} frame;

// A push constant or frame value as a condition reads it. lavapipe (Mesa 22.3) looks for
// such values in a kernel's branches and loop bounds and, at its first dispatches, tries
// the kernel with them inlined and compiles it once more: half a second of a first frame
// with an empty shader cache. Adding gl_NumWorkGroups.z - 1, zero since every dispatch
// here is one workgroup deep, hides the value from that search for one addition.
uint not_inlined(uint value) {
    return value + gl_NumWorkGroups.z - 1u;
}

// The scene's read-only arrays, bound as texel buffers of 32-bit words and read by one
// load_* function per struct. lavapipe gathers a texel buffer's words in straight-line
// SIMD code, where it reads a storage buffer lane by lane with a branch per word.
layout(set = 0, binding = BINDING_NODES) uniform usamplerBuffer node_words;
layout(set = 0, binding = BINDING_TRIANGLES) uniform usamplerBuffer triangle_words;
layout(set = 0, binding = BINDING_TRIANGLE_INDICES) uniform usamplerBuffer triangle_index_words;
layout(set = 0, binding = BINDING_VERTICES) uniform usamplerBuffer vertex_words;
layout(set = 0, binding = BINDING_VERTEX_MATERIALS) uniform usamplerBuffer vertex_material_words;
layout(set = 0, binding = BINDING_MATERIALS) uniform usamplerBuffer material_words;
layout(set = 0, binding = BINDING_LIGHTS) uniform usamplerBuffer light_words;
layout(set = 0, binding = BINDING_SPHERES) uniform usamplerBuffer sphere_words;
layout(set = 0, binding = BINDING_PLANES) uniform usamplerBuffer plane_words;
layout(set = 0, binding = BINDING_TEXTURES) uniform usamplerBuffer texture_words;
layout(set = 0, binding = BINDING_TEXELS) uniform usamplerBuffer texel_words;

// Four words (a texel of the RGBA32UI views) and one word (the R32UI views).
uvec4 words4(usamplerBuffer b, uint texel) {
    return texelFetch(b, int(texel));
}

vec3 xyz(uvec4 w) {
    return uintBitsToFloat(w.xyz);
}

float wf(uint w) {
    return uintBitsToFloat(w);
}

GpuBvhNode load_node(uint i) {
    uvec4 a = words4(node_words, 2u * i);
    uvec4 b = words4(node_words, 2u * i + 1u);
    return GpuBvhNode(xyz(a), a.w, xyz(b), b.w);
}

GpuTriangle load_triangle(uint i) {
    uvec4 a = words4(triangle_words, 3u * i);
    uvec4 b = words4(triangle_words, 3u * i + 1u);
    uvec4 c = words4(triangle_words, 3u * i + 2u);
    return GpuTriangle(xyz(a), a.w, xyz(b), b.w, xyz(c), c.w);
}

GpuTriangleIndices load_triangle_indices(uint i) {
    GpuTriangleIndices t;
    for (uint k = 0u; k < 3u; ++k) {
        t.vertices[k] = texelFetch(triangle_index_words, int(3u * i + k)).x;
    }
    return t;
}

GpuVertex load_vertex(uint i) {
    uvec4 a = words4(vertex_words, 2u * i);
    uvec4 b = words4(vertex_words, 2u * i + 1u);
    return GpuVertex(xyz(a), wf(a.w), xyz(b), wf(b.w));
}

uint load_vertex_material(uint i) {
    return texelFetch(vertex_material_words, int(i)).x;
}

GpuMaterial load_material(uint i) {
    uvec4 w[6];
    for (uint k = 0u; k < 6u; ++k) {
        w[k] = words4(material_words, 6u * i + k);
    }
    return GpuMaterial(xyz(w[0]), wf(w[0].w), xyz(w[1]), wf(w[1].w), xyz(w[2]), w[2].w, xyz(w[3]), w[3].w,
                       xyz(w[4]), w[4].w, xyz(w[5]), w[5].w);
}

GpuLight load_light(uint i) {
    uvec4 w[9];
    for (uint k = 0u; k < 9u; ++k) {
        w[k] = words4(light_words, 9u * i + k);
    }
    GpuLight l;
    l.position = xyz(w[0]);
    l.kind = w[0].w;
    l.ambient = xyz(w[1]);
    l.constant_attenuation = wf(w[1].w);
    l.diffuse = xyz(w[2]);
    l.linear_attenuation = wf(w[2].w);
    l.specular = xyz(w[3]);
    l.quadratic_attenuation = wf(w[3].w);
    l.spot_direction = xyz(w[4]);
    l.spot_cos_cutoff = wf(w[4].w);
    l.spot_exponent = wf(w[5].x);
    l.range = wf(w[5].y);
    l.cone_scale = wf(w[5].z);
    l.cone_offset = wf(w[5].w);
    l.spot_cutoff_is_180 = w[6].x;
    l._pad = uint[3](w[6].y, w[6].z, w[6].w);
    l.area_u = xyz(w[7]);
    l.samples = w[7].w;
    l.area_v = xyz(w[8]);
    l.radius = wf(w[8].w);
    return l;
}

GpuSphere load_sphere(uint i) {
    uvec4 a = words4(sphere_words, 2u * i);
    uvec4 b = words4(sphere_words, 2u * i + 1u);
    return GpuSphere(xyz(a), wf(a.w), b.x, uint[3](b.y, b.z, b.w));
}

GpuPlane load_plane(uint i) {
    uvec4 a = words4(plane_words, 2u * i);
    uvec4 b = words4(plane_words, 2u * i + 1u);
    return GpuPlane(xyz(a), wf(a.w), b.x, uint[3](b.y, b.z, b.w));
}

GpuTexture load_texture(uint i) {
    uvec4 a = words4(texture_words, 2u * i);
    uvec4 b = words4(texture_words, 2u * i + 1u);
    return GpuTexture(a.x, a.y, a.z, a.w, b.x, uint[3](b.y, b.z, b.w));
}

vec4 load_texel(uint i) {
    return uintBitsToFloat(words4(texel_words, i));
}

// Front and back Gouraud colours per vertex, written by vertex.comp, read by render.comp.
layout(set = 0, binding = BINDING_VERTEX_COLORS, std430) buffer VertexColorBuffer { vec4 vertex_colors[]; };

// The tile of the image one render dispatch covers (GpuTile); the vertex pass uses
// origin_x as its first vertex.
layout(push_constant) uniform TileBlock {
    uint origin_x;
    uint origin_y;
    uint width;
    uint height;
    uint output_first_pixel;
    uint aov;
    uint _pad0;
    uint _pad1;
} tile;

// Traversal stack entries, set from the BVH's real depth at pipeline creation.
layout(constant_id = SPEC_STACK_SIZE) const uint STACK_SIZE = 64;

// Features the scene uses, set at pipeline creation (gpu/pipeline.rs): the driver's
// compiler drops the code of the others, which keeps the SIMD kernel of a simple scene
// small. Each guards code that would do nothing for such a scene anyway.
layout(constant_id = SPEC_FEATURE_WHITTED) const bool FEATURE_WHITTED = true;
layout(constant_id = SPEC_FEATURE_AREA_LIGHTS) const bool FEATURE_AREA_LIGHTS = true;
layout(constant_id = SPEC_FEATURE_TEXTURES) const bool FEATURE_TEXTURES = true;
layout(constant_id = SPEC_FEATURE_TRANSPARENT_SHADOWS) const bool FEATURE_TRANSPARENT_SHADOWS = true;
// The render kernel comes in two pipelines, one for the image and one for the outputs
// beside it: each alone is what lavapipe compiles at the first frame.
layout(constant_id = SPEC_FEATURE_AOV) const bool FEATURE_AOV = false;

const float INFINITY = 1.0 / 0.0;
