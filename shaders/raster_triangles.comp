// Per-triangle 2D pass: one invocation per tile of a triangle's bounding
// box (triangle_tile.glsl). Overlaps resolve as in the other 2D passes, by
// atomicMax on 1-based scene-order ids; resolve.comp colours them.
#version 460
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#include "trazo_constants.glsl"

layout(local_size_x = WORKGROUP_SIZE) in;

layout(std430, set = 0, binding = 3) buffer Ids {
    uint ids[];
};
#include "compute_push.glsl"
#define COMPLETION_BINDING 4
#define COMPLETION_SUBGROUP
#define COMPLETION_SLOT 2
#include "completion.glsl"
#include "triangle_tile.glsl"

void plot(int x, int y, int index, uint id) {
    atomicMax(ids[index], id);
}

void main() {
    tile_item(gl_GlobalInvocationID.x);
    if (gl_GlobalInvocationID.x < pc.count) {
        record_completion();
    }
}
