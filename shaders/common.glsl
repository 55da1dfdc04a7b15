// Structs and buffers shared by every kernel. Each struct matches its namesake in
// src/layout.rs field by field (tests/layout.rs checks the offsets); binding numbers and
// constants come from src/layout.rs as macro definitions.

struct GpuWideNode {
    vec3 p;
    uint e_imask;
    uint child_base;
    uint primitive_base;
    uvec2 meta;
    uvec2 min_x;
    uvec2 max_x;
    uvec2 min_y;
    uvec2 max_y;
    uvec2 min_z;
    uvec2 max_z;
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
    vec3 bvh_min;
    uint _pad_min;
    vec3 bvh_max;
    uint _pad_max;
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
// SIMD code, where it reads a storage buffer lane by lane with a branch per word. They
// are storage texel buffers (STORAGE_TEXELS, read by imageLoad), which lavapipe 25 reads
// faster than uniform ones, where the device has the descriptors for them
// (gpu::pipeline::TexelBuffers); else uniform texel buffers, declared as textures
// without a sampler (GL_EXT_samplerless_texture_functions): a sampled image of buffer
// dimension is not valid SPIR-V, and Mesa 25 says so.
#ifdef STORAGE_TEXELS
layout(set = 0, binding = BINDING_NODES, rgba32ui) uniform readonly uimageBuffer node_words;
layout(set = 0, binding = BINDING_TRIANGLES, rgba32ui) uniform readonly uimageBuffer triangle_words;
layout(set = 0, binding = BINDING_TRIANGLE_INDICES, r32ui) uniform readonly uimageBuffer triangle_index_words;
layout(set = 0, binding = BINDING_VERTICES, rgba32ui) uniform readonly uimageBuffer vertex_words;
layout(set = 0, binding = BINDING_VERTEX_MATERIALS, r32ui) uniform readonly uimageBuffer vertex_material_words;
layout(set = 0, binding = BINDING_MATERIALS, rgba32ui) uniform readonly uimageBuffer material_words;
layout(set = 0, binding = BINDING_LIGHTS, rgba32ui) uniform readonly uimageBuffer light_words;
layout(set = 0, binding = BINDING_SPHERES, rgba32ui) uniform readonly uimageBuffer sphere_words;
layout(set = 0, binding = BINDING_PLANES, rgba32ui) uniform readonly uimageBuffer plane_words;
layout(set = 0, binding = BINDING_TEXTURES, rgba32ui) uniform readonly uimageBuffer texture_words;
layout(set = 0, binding = BINDING_TEXELS, rgba32ui) uniform readonly uimageBuffer texel_words;

// Texel `texel` of a view: four words of an RGBA32UI view, the first of an R32UI one. (A
// macro: an image parameter would need the format of each view.)
#define fetch_words(view, texel) imageLoad(view, int(texel))
#else
layout(set = 0, binding = BINDING_NODES) uniform utextureBuffer node_words;
layout(set = 0, binding = BINDING_TRIANGLES) uniform utextureBuffer triangle_words;
layout(set = 0, binding = BINDING_TRIANGLE_INDICES) uniform utextureBuffer triangle_index_words;
layout(set = 0, binding = BINDING_VERTICES) uniform utextureBuffer vertex_words;
layout(set = 0, binding = BINDING_VERTEX_MATERIALS) uniform utextureBuffer vertex_material_words;
layout(set = 0, binding = BINDING_MATERIALS) uniform utextureBuffer material_words;
layout(set = 0, binding = BINDING_LIGHTS) uniform utextureBuffer light_words;
layout(set = 0, binding = BINDING_SPHERES) uniform utextureBuffer sphere_words;
layout(set = 0, binding = BINDING_PLANES) uniform utextureBuffer plane_words;
layout(set = 0, binding = BINDING_TEXTURES) uniform utextureBuffer texture_words;
layout(set = 0, binding = BINDING_TEXELS) uniform utextureBuffer texel_words;

// Texel `texel` of a view: four words of an RGBA32UI view, the first of an R32UI one.
uvec4 fetch_words(utextureBuffer view, uint texel) {
    return texelFetch(view, int(texel));
}
#endif

// The first three words of a texel as a vec3, and one word as a float.
vec3 words_as_vec3(uvec4 words) {
    return uintBitsToFloat(words.xyz);
}

float word_as_float(uint word) {
    return uintBitsToFloat(word);
}

// A node of the wide tree is five texels (GpuWideNode in src/layout.rs).
GpuWideNode load_node(uint i) {
    uvec4 a = fetch_words(node_words, 5u * i);
    uvec4 b = fetch_words(node_words, 5u * i + 1u);
    uvec4 c = fetch_words(node_words, 5u * i + 2u);
    uvec4 d = fetch_words(node_words, 5u * i + 3u);
    uvec4 e = fetch_words(node_words, 5u * i + 4u);
    return GpuWideNode(words_as_vec3(a), a.w, b.x, b.y, b.zw, c.xy, c.zw, d.xy, d.zw, e.xy, e.zw);
}

GpuTriangle load_triangle(uint i) {
    uvec4 a = fetch_words(triangle_words, 3u * i);
    uvec4 b = fetch_words(triangle_words, 3u * i + 1u);
    uvec4 c = fetch_words(triangle_words, 3u * i + 2u);
    return GpuTriangle(words_as_vec3(a), a.w, words_as_vec3(b), b.w, words_as_vec3(c), c.w);
}

GpuTriangleIndices load_triangle_indices(uint i) {
    GpuTriangleIndices t;
    for (uint k = 0u; k < 3u; ++k) {
        t.vertices[k] = fetch_words(triangle_index_words, 3u * i + k).x;
    }
    return t;
}

GpuVertex load_vertex(uint i) {
    uvec4 a = fetch_words(vertex_words, 2u * i);
    uvec4 b = fetch_words(vertex_words, 2u * i + 1u);
    return GpuVertex(words_as_vec3(a), word_as_float(a.w), words_as_vec3(b), word_as_float(b.w));
}

uint load_vertex_material(uint i) {
    return fetch_words(vertex_material_words, i).x;
}

GpuMaterial load_material(uint i) {
    uvec4 w[6];
    for (uint k = 0u; k < 6u; ++k) {
        w[k] = fetch_words(material_words, 6u * i + k);
    }
    return GpuMaterial(words_as_vec3(w[0]), word_as_float(w[0].w), words_as_vec3(w[1]), word_as_float(w[1].w), words_as_vec3(w[2]), w[2].w, words_as_vec3(w[3]), w[3].w,
                       words_as_vec3(w[4]), w[4].w, words_as_vec3(w[5]), w[5].w);
}

GpuLight load_light(uint i) {
    uvec4 w[9];
    for (uint k = 0u; k < 9u; ++k) {
        w[k] = fetch_words(light_words, 9u * i + k);
    }
    GpuLight l;
    l.position = words_as_vec3(w[0]);
    l.kind = w[0].w;
    l.ambient = words_as_vec3(w[1]);
    l.constant_attenuation = word_as_float(w[1].w);
    l.diffuse = words_as_vec3(w[2]);
    l.linear_attenuation = word_as_float(w[2].w);
    l.specular = words_as_vec3(w[3]);
    l.quadratic_attenuation = word_as_float(w[3].w);
    l.spot_direction = words_as_vec3(w[4]);
    l.spot_cos_cutoff = word_as_float(w[4].w);
    l.spot_exponent = word_as_float(w[5].x);
    l.range = word_as_float(w[5].y);
    l.cone_scale = word_as_float(w[5].z);
    l.cone_offset = word_as_float(w[5].w);
    l.spot_cutoff_is_180 = w[6].x;
    l._pad = uint[3](w[6].y, w[6].z, w[6].w);
    l.area_u = words_as_vec3(w[7]);
    l.samples = w[7].w;
    l.area_v = words_as_vec3(w[8]);
    l.radius = word_as_float(w[8].w);
    return l;
}

// The spheres and planes of a scene with few of them (GpuAnalytic in src/layout.rs), as
// texels. The loops over them are unrolled where SPHERE_COUNT and PLANE_COUNT are
// constants, and at those constant addresses lavapipe reads the block once for all lanes.
layout(set = 0, binding = BINDING_ANALYTIC, std140) uniform AnalyticBlock {
    uvec4 spheres[2 * ANALYTIC_SPHERES];
    uvec4 planes[2 * ANALYTIC_PLANES];
} analytic;

// The scene's sphere and plane counts where AnalyticBlock holds them, else
// COUNT_FROM_FRAME: the loops then run to the frame's count over the texel buffers.
layout(constant_id = SPEC_SPHERE_COUNT) const uint SPHERE_COUNT = COUNT_FROM_FRAME;
layout(constant_id = SPEC_PLANE_COUNT) const uint PLANE_COUNT = COUNT_FROM_FRAME;

uint sphere_count() {
    return SPHERE_COUNT != COUNT_FROM_FRAME ? SPHERE_COUNT : not_inlined(frame.sphere_count);
}

uint plane_count() {
    return PLANE_COUNT != COUNT_FROM_FRAME ? PLANE_COUNT : not_inlined(frame.plane_count);
}

GpuSphere load_sphere(uint i) {
    uvec4 a;
    uvec4 b;
    if (SPHERE_COUNT != COUNT_FROM_FRAME) {
        a = analytic.spheres[2u * i];
        b = analytic.spheres[2u * i + 1u];
    } else {
        a = fetch_words(sphere_words, 2u * i);
        b = fetch_words(sphere_words, 2u * i + 1u);
    }
    return GpuSphere(words_as_vec3(a), word_as_float(a.w), b.x, uint[3](b.y, b.z, b.w));
}

GpuPlane load_plane(uint i) {
    uvec4 a;
    uvec4 b;
    if (PLANE_COUNT != COUNT_FROM_FRAME) {
        a = analytic.planes[2u * i];
        b = analytic.planes[2u * i + 1u];
    } else {
        a = fetch_words(plane_words, 2u * i);
        b = fetch_words(plane_words, 2u * i + 1u);
    }
    return GpuPlane(words_as_vec3(a), word_as_float(a.w), b.x, uint[3](b.y, b.z, b.w));
}

GpuTexture load_texture(uint i) {
    uvec4 a = fetch_words(texture_words, 2u * i);
    uvec4 b = fetch_words(texture_words, 2u * i + 1u);
    return GpuTexture(a.x, a.y, a.z, a.w, b.x, uint[3](b.y, b.z, b.w));
}

vec4 load_texel(uint i) {
    return uintBitsToFloat(fetch_words(texel_words, i));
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
    uint group_stride;
    uint _pad;
} tile;

// The workgroup whose work this one does: the rows of the dispatch's workgroups in
// another order, row y of n doing the work of row y * tile.group_stride % n, the stride
// coprime to n. lavapipe hands each of its threads a contiguous range of a dispatch's
// workgroups, row by row; with a stride near n times the golden ratio, every such range
// spreads over the whole tile or list, so that no thread gets all the sky and another all
// the scene, while each row is still walked in order, as the memory's prefetchers like
// (gpu::render::group_stride). A stride of 1 keeps the dispatch's own order.
uvec2 spread_group() {
    return uvec2(gl_WorkGroupID.x, gl_WorkGroupID.y * not_inlined(tile.group_stride) % gl_NumWorkGroups.y);
}

// The invocation's place in a list dispatched in spread rows of one-dimensional
// workgroups (the trace kernel's one ray or packet an invocation, the layout kernel's
// elements: Renderer::record_trace).
uint list_invocation() {
    uvec2 group = spread_group();
    return (group.y * gl_NumWorkGroups.x + group.x) * gl_WorkGroupSize.x + gl_LocalInvocationID.x;
}

// Traversal stack entries, set from the BVH's real depth at pipeline creation.
layout(constant_id = SPEC_STACK_SIZE) const uint STACK_SIZE = 64;
// Ray stack entries of the Whitted walk, the scene's max_depth plus one: lavapipe zeroes
// a kernel's local arrays at every batch of invocations.
layout(constant_id = SPEC_RAY_STACK_SIZE) const uint RAY_STACK_SIZE = MAX_RAY_DEPTH + 1u;

// Features the scene uses, set at pipeline creation (gpu/pipeline.rs): the driver's
// compiler drops the code of the others, which keeps the SIMD kernel of a simple scene
// small. Each guards code that would do nothing for such a scene anyway; lavapipe runs
// every branch of the code it keeps, taken or not.
layout(constant_id = SPEC_FEATURE_WHITTED) const bool FEATURE_WHITTED = true;
layout(constant_id = SPEC_FEATURE_AREA_LIGHTS) const bool FEATURE_AREA_LIGHTS = true;
layout(constant_id = SPEC_FEATURE_TEXTURES) const bool FEATURE_TEXTURES = true;
layout(constant_id = SPEC_FEATURE_TRANSPARENT_SHADOWS) const bool FEATURE_TRANSPARENT_SHADOWS = true;
layout(constant_id = SPEC_FEATURE_GOURAUD) const bool FEATURE_GOURAUD = true;
layout(constant_id = SPEC_FEATURE_ANALYTIC) const bool FEATURE_ANALYTIC = true;
// The render kernel comes in two pipelines, one for the image and one for the outputs
// beside it: each alone is what lavapipe compiles at the first frame.
layout(constant_id = SPEC_FEATURE_AOV) const bool FEATURE_AOV = false;

const float INFINITY = 1.0 / 0.0;
