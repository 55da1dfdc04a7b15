#version 460
#extension GL_EXT_samplerless_texture_functions : require
// Copies one of the scene's arrays, element by element, through the function the kernels
// read it by into aliases of the ray-hit buffer (copy_element, generated in abi.glsl), for
// the tests: they compare the copy with the bytes uploaded, and read glslang's std430
// offsets of every struct from the copies' blocks. The array's binding is in push.binding,
// the first element in push.first and the count in push.count. Renders never run it.

#include "abi.glsl"

layout(local_size_x = TRACE_WORKGROUP_SIZE) in;

#include "common.glsl"

void main() {
    // Dispatched as the trace kernel's one ray an invocation is.
    uint invocation = list_invocation(push.group_stride);
    if (invocation >= not_inlined(push.count)) {
        return;
    }
    copy_element(not_inlined(push.binding), push.first + invocation);
}
