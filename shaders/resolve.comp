// Resolve: turns the id buffer both compute raster passes wrote into colours.
// Rasterizing ids (atomicMax) and colouring afterwards is what makes the
// result independent of invocation order; one invocation per pixel.
#version 460
#extension GL_GOOGLE_include_directive : require
#include "trazo_constants.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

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
    ivec2 p = ivec2(gl_GlobalInvocationID.xy) + ivec2(0, int(pc.slice_row0));
    int i = slice_index(p.x, p.y);
    if (i < 0) {
        return;
    }
    imageStore(target, p, unpackUnorm4x8(colors[ids[i]]));
}
