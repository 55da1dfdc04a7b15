#version 460
#extension GL_EXT_samplerless_texture_functions : require
// Copies one of the scene's arrays, element by element, through its load_* function into
// the output at BINDING_RAY_HITS, for the tests: tests/gpu_loaders.rs compares the copy
// with the bytes uploaded, and tests/layout.rs reads glslang's std430 offsets of every
// struct from the output blocks declared here. The array's binding is in tile.height, the
// first element in tile.origin_x and the count in tile.width. Renders never run it.

layout(local_size_x = TRACE_WORKGROUP_SIZE) in;

#include "common.glsl"

layout(set = 0, binding = BINDING_RAY_HITS, std430) writeonly buffer NodeCopy { GpuWideNode node_copy[]; };
layout(set = 0, binding = BINDING_RAY_HITS, std430) writeonly buffer TriangleCopy { GpuTriangle triangle_copy[]; };
layout(set = 0, binding = BINDING_RAY_HITS, std430) writeonly buffer TriangleIndexCopy {
    GpuTriangleIndices triangle_index_copy[];
};
layout(set = 0, binding = BINDING_RAY_HITS, std430) writeonly buffer VertexCopy { GpuVertex vertex_copy[]; };
layout(set = 0, binding = BINDING_RAY_HITS, std430) writeonly buffer WordCopy { uint word_copy[]; };
layout(set = 0, binding = BINDING_RAY_HITS, std430) writeonly buffer MaterialCopy { GpuMaterial material_copy[]; };
layout(set = 0, binding = BINDING_RAY_HITS, std430) writeonly buffer LightCopy { GpuLight light_copy[]; };
layout(set = 0, binding = BINDING_RAY_HITS, std430) writeonly buffer SphereCopy { GpuSphere sphere_copy[]; };
layout(set = 0, binding = BINDING_RAY_HITS, std430) writeonly buffer PlaneCopy { GpuPlane plane_copy[]; };
layout(set = 0, binding = BINDING_RAY_HITS, std430) writeonly buffer TextureCopy { GpuTexture texture_copy[]; };
layout(set = 0, binding = BINDING_RAY_HITS, std430) writeonly buffer TexelCopy { vec4 texel_copy[]; };

void main() {
    // Dispatched as the trace kernel's one ray an invocation is.
    uint invocation = list_invocation();
    if (invocation >= not_inlined(tile.width)) {
        return;
    }
    uint i = tile.origin_x + invocation;
    switch (not_inlined(tile.height)) {
    case BINDING_NODES:
        node_copy[i] = load_node(i);
        break;
    case BINDING_TRIANGLES:
        triangle_copy[i] = load_triangle(i);
        break;
    case BINDING_TRIANGLE_INDICES:
        triangle_index_copy[i] = load_triangle_indices(i);
        break;
    case BINDING_VERTICES:
        vertex_copy[i] = load_vertex(i);
        break;
    case BINDING_VERTEX_MATERIALS:
        word_copy[i] = load_vertex_material(i);
        break;
    case BINDING_MATERIALS:
        material_copy[i] = load_material(i);
        break;
    case BINDING_LIGHTS:
        light_copy[i] = load_light(i);
        break;
    case BINDING_SPHERES:
        sphere_copy[i] = load_sphere(i);
        break;
    case BINDING_PLANES:
        plane_copy[i] = load_plane(i);
        break;
    case BINDING_TEXTURES:
        texture_copy[i] = load_texture(i);
        break;
    case BINDING_TEXELS:
        texel_copy[i] = load_texel(i);
        break;
    }
}
