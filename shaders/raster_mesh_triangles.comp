// Per-triangle 3D visibility pass: one invocation per tile of a triangle's
// bounding box (triangle_tile.glsl), keeping per pixel the 64-bit minimum
// of (inverted depth bits << 32 | triangle index) exactly as
// raster_mesh.comp does: the same lavapipe-identical depth (depth.glsl),
// the same coverage, so the same visible triangle, ties to the lower id.
#version 460
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#extension GL_EXT_shader_atomic_int64 : require
#include "trazo_constants.glsl"

layout(local_size_x = WORKGROUP_SIZE) in;

layout(std430, set = 0, binding = 3) buffer Visibility {
    uint64_t vis[];
};
// Depth plane of each triangle of the batch (see raster_mesh.comp).
layout(std430, set = 0, binding = 4) readonly buffer Planes {
    vec4 planes[];
};
#include "compute_push.glsl"
#define COMPLETION_BINDING 5
#define COMPLETION_SUBGROUP
#define COMPLETION_SLOT 1
#include "completion.glsl"
#include "triangle_tile.glsl"
#include "depth.glsl"

void plot(int x, int y, int index, uint id) {
    float z = plane_depth(planes[id], x, y, (pc.flags & DEPTH_FLAG_FUSED) != 0u);
    // GREATER against the cleared depth 0 never passes at 0.
    if (!(z > 0.0)) {
        return;
    }
    uint key = ~floatBitsToUint(z);
    atomicMin(vis[index], (uint64_t(key) << 32) | uint64_t(pc.id_base + id));
}

void main() {
    tile_item(gl_GlobalInvocationID.x);
    if (gl_GlobalInvocationID.x < pc.count) {
        record_completion();
    }
}
