// GPU geometry stage, pass 2: one invocation (of one workgroup) turns the length of the clip
// list into the clip pass's indirect dispatch.
#version 460
#extension GL_GOOGLE_include_directive : require
#include "trazo_constants.glsl"
#include "geometry_io.glsl"

void main() {
    if (gl_LocalInvocationID.x != 0u) {
        return;
    }
    uint n = header.list_counts[LIST_CLIP];
    header.clip_groups = uvec3((n + WORKGROUP_SIZE - 1u) / WORKGROUP_SIZE, 1u, 1u);
}
