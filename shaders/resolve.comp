// Resolve: turns the id buffer both compute raster passes wrote into colours.
// Rasterizing ids (atomicMax) and colouring afterwards is what makes the
// result independent of invocation order. One invocation per column of
// RESOLVE_ROWS pixels, WORKGROUP_SIZE columns a workgroup.
#version 460
#extension GL_GOOGLE_include_directive : require
#include "trazo_constants.glsl"

layout(local_size_x = WORKGROUP_SIZE, local_size_y = 1) in;

layout(std430, set = 0, binding = 0) readonly buffer Ids {
    uint ids[];
};
// colors[0] is the background, colors[id] primitive id's colour, RGBA8
// packed little-endian (r | g << 8 | b << 16 | a << 24).
layout(std430, set = 0, binding = 1) readonly buffer Colors {
    uint colors[];
};
layout(set = 0, binding = 2, rgba8) uniform writeonly image2D target;

#include "compute_push.glsl"

void main() {
    int x = int(gl_GlobalInvocationID.x);
    int y0 = int(gl_GlobalInvocationID.y * RESOLVE_ROWS + pc.slice_row0);
    for (int k = 0; k < int(RESOLVE_ROWS); k++) {
        int i = slice_index(x, y0 + k);
        if (i < 0) {
            return;
        }
        imageStore(target, ivec2(x, y0 + k), unpackUnorm4x8(colors[ids[i]]));
    }
}
