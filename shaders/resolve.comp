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

layout(push_constant) uniform Push {
    uint width;
    uint height;
} pc;

void main() {
    uvec2 p = gl_GlobalInvocationID.xy;
    if (p.x >= pc.width || p.y >= pc.height) {
        return;
    }
    uint id = ids[p.y * pc.width + p.x];
    imageStore(target, ivec2(p), unpackUnorm4x8(colors[id]));
}
