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

layout(set = 0, binding = BINDING_NODES, std430) readonly buffer NodeBuffer { GpuBvhNode nodes[]; };
layout(set = 0, binding = BINDING_TRIANGLES, std430) readonly buffer TriangleBuffer { GpuTriangle triangles[]; };
layout(set = 0, binding = BINDING_TRIANGLE_INDICES, std430) readonly buffer TriangleIndexBuffer { GpuTriangleIndices triangle_indices[]; };
layout(set = 0, binding = BINDING_VERTICES, std430) readonly buffer VertexBuffer { GpuVertex vertices[]; };
layout(set = 0, binding = BINDING_VERTEX_MATERIALS, std430) readonly buffer VertexMaterialBuffer { uint vertex_materials[]; };
layout(set = 0, binding = BINDING_MATERIALS, std430) readonly buffer MaterialBuffer { GpuMaterial materials[]; };
layout(set = 0, binding = BINDING_LIGHTS, std430) readonly buffer LightBuffer { GpuLight lights[]; };
layout(set = 0, binding = BINDING_SPHERES, std430) readonly buffer SphereBuffer { GpuSphere spheres[]; };
layout(set = 0, binding = BINDING_PLANES, std430) readonly buffer PlaneBuffer { GpuPlane planes[]; };

layout(set = 0, binding = BINDING_TEXTURES, std430) readonly buffer TextureBuffer { GpuTexture textures[]; };
layout(set = 0, binding = BINDING_TEXELS, std430) readonly buffer TexelBuffer { vec4 texels[]; };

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
