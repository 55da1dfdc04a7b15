#version 460
#extension GL_EXT_samplerless_texture_functions : require
// The Gouraud pass: the illumination model at every vertex of a Gouraud-shaded mesh, with
// its normal (front colour) and with its normal flipped (back colour). Mirrors
// shading::vertex_colors in src/cpu/shading.rs.

#include "abi.glsl"

layout(local_size_x = VERTEX_WORKGROUP_SIZE) in;

#include "common.glsl"
#include "traverse.glsl"
#include "shading.glsl"

void main() {
    if (gl_GlobalInvocationID.x >= not_inlined(push.vertex_count)) {
        return;
    }
    uint index = push.first_vertex + gl_GlobalInvocationID.x;
    if (index >= not_inlined(frame.vertex_count)) {
        return;
    }
    uint material_index = load_vertex_material(index);
    if (material_index == NO_MATERIAL) {
        vertex_colors[2u * index] = vec4(0.0);
        vertex_colors[2u * index + 1u] = vec4(0.0);
        return;
    }
    GpuVertex vertex = load_vertex(index);
    GpuMaterial material = load_material(material_index);
    vec3 v = view_direction(vertex.position);
    // One call site of illuminate, for the front (side 0) and back (side 1) colours.
    for (uint side = 0u; side < 2u; ++side) {
        vec3 n = side == 0u ? vertex.normal : -vertex.normal;
        vertex_colors[2u * index + side] = vec4(illuminate(vertex.position, n, v, n, material, vertex_seed(index)), 1.0);
    }
}
