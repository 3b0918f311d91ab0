// GPU geometry stage, pass 4: per workgroup of input triangles, where each
// one's output starts within the workgroup's (counts[] becomes
// offset << 4 | count), the workgroup's total (blocks[], which the scan
// turns into output slots) and the triangles that output any (emit_list,
// or emit_clipped_list for those the clip pass counted).
// Prefixes use subgroup operations, whose order is the local invocation
// order on the devices this runs on (checked: GEOMETRY_ERROR_SUBGROUPS
// otherwise).
#version 460
#extension GL_GOOGLE_include_directive : require
#include "trazo_constants.glsl"
#include "geometry_io.glsl"

// Per subgroup: its triangles' output count.
shared uint subgroup_counts[WORKGROUP_SIZE];

void main() {
    uint lid = gl_LocalInvocationID.x;
    uint tri = gl_GlobalInvocationID.x;
    uint c = tri < pc.triangle_count ? counts[tri] : 0u;
    uint n = c & ~CLIPPED_FLAG;
    bool clipped = c >= CLIPPED_FLAG;
    if (gl_LocalInvocationIndex != gl_SubgroupID * gl_SubgroupSize + gl_SubgroupInvocationID) {
        atomicOr(header.stats[STAT_ERROR], uint(GEOMETRY_ERROR_SUBGROUPS));
    }
    uint before = subgroupExclusiveAdd(n);
    uint in_subgroup = subgroupAdd(n);
    append(LIST_EMIT, n > 0u && !clipped, tri);
    append(LIST_EMIT_CLIPPED, n > 0u && clipped, tri);
    if (subgroupElect()) {
        subgroup_counts[gl_SubgroupID] = in_subgroup;
    }
    barrier();
    for (uint s = 0u; s < gl_SubgroupID; s++) {
        before += subgroup_counts[s];
    }
    if (tri < pc.triangle_count) {
        counts[tri] = before << 4u | n;
    }
    if (lid == 0u) {
        uint total = 0u;
        for (uint s = 0u; s < gl_NumSubgroups; s++) {
            total += subgroup_counts[s];
        }
        blocks[gl_WorkGroupID.x] = total;
        if (total != 0u) {
            atomicAdd(header.stats[STAT_OUTPUT], total);
        }
    }
}
