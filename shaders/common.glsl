// What every kernel shares: the generated header of structs, constants, bindings and
// decoders (abi.glsl, written by build.rs from src/abi), and the few functions around it.

#include "abi.glsl"

// A push constant or frame value as a condition reads it. lavapipe looks for such values
// in a kernel's branches and loop bounds and, at its first dispatches, tries the kernel
// with them inlined and compiles it once more, which a first frame with an empty shader
// cache waits for. Adding gl_NumWorkGroups.z - 1, zero since every dispatch here is one
// workgroup deep, hides the value from that search for one addition.
uint not_inlined(uint value) {
    return value + gl_NumWorkGroups.z - 1u;
}

// The scene's sphere and plane counts where the analytic block holds them (its loops then
// unroll, and lavapipe reads the block once for all lanes at their constant addresses),
// else COUNT_FROM_FRAME: the loops then run to the frame's count over the texel buffers.
uint sphere_count() {
    return SPHERE_COUNT != COUNT_FROM_FRAME ? SPHERE_COUNT : not_inlined(frame.sphere_count);
}

uint plane_count() {
    return PLANE_COUNT != COUNT_FROM_FRAME ? PLANE_COUNT : not_inlined(frame.plane_count);
}

GpuSphere load_sphere(uint i) {
    return SPHERE_COUNT != COUNT_FROM_FRAME ? load_analytic_sphere(i) : load_sphere_texels(i);
}

GpuPlane load_plane(uint i) {
    return PLANE_COUNT != COUNT_FROM_FRAME ? load_analytic_plane(i) : load_plane_texels(i);
}

// The workgroup whose work this one does: the rows of the dispatch's workgroups in
// another order, row y of n doing the work of row y * stride % n, the stride coprime to
// n. lavapipe hands each of its threads a contiguous range of a dispatch's workgroups,
// row by row; with a stride near n times the golden ratio, every such range spreads over
// the whole tile or list, so that no thread gets all the sky and another all the scene,
// while each row is still walked in order, as the memory's prefetchers like
// (gpu::commands::group_stride). A stride of 1 keeps the dispatch's own order.
uvec2 spread_group(uint stride) {
    return uvec2(gl_WorkGroupID.x, gl_WorkGroupID.y * not_inlined(stride) % gl_NumWorkGroups.y);
}

// The invocation's place in a list dispatched in spread rows of one-dimensional
// workgroups (the trace kernel's one ray or packet an invocation, the layout kernel's
// elements: gpu::commands::record_trace).
uint list_invocation(uint stride) {
    uvec2 group = spread_group(stride);
    return (group.y * gl_NumWorkGroups.x + group.x) * gl_WorkGroupSize.x + gl_LocalInvocationID.x;
}

const float INFINITY = 1.0 / 0.0;
