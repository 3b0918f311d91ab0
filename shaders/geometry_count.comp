// GPU geometry stage, pass 1 of 3: runs the stage on each input triangle
// without writing it. It stores how many triangles each outputs and where
// they start within its workgroup's (counts[]), each workgroup's total
// (blocks[], which the scan turns into output slots), appends the
// triangles that output any to emit_list, and sums the GeometryStats per
// workgroup, then once into the header. Prefixes use subgroup operations,
// whose order is the local invocation order on the devices this runs on
// (checked: GEOMETRY_ERROR_SUBGROUPS otherwise). See include/geometry.glsl.
#version 460
#extension GL_GOOGLE_include_directive : require
#extension GL_KHR_shader_subgroup_arithmetic : require
#extension GL_KHR_shader_subgroup_ballot : require
#include "trazo_constants.glsl"
#define GEOMETRY_EMIT 0
#include "geometry.glsl"

// Per workgroup: the stats, then (index STAT_OUTPUT) the triangles out.
shared uint group_stats[8];
// Per subgroup: its triangles' output count.
shared uint subgroup_counts[WORKGROUP_SIZE];

void main() {
    uint lid = gl_LocalInvocationID.x;
    if (lid < 8u) {
        group_stats[lid] = 0u;
    }
    uint tri = gl_GlobalInvocationID.x;
    uint n = 0u;
    if (tri < pc.triangle_count) {
        count_stat(STAT_INPUT);
        n = run_triangle(tri, 0u);
    }
    stats[STAT_OUTPUT] = n;
    if (gl_LocalInvocationIndex != gl_SubgroupID * gl_SubgroupSize + gl_SubgroupInvocationID) {
        atomicOr(header.stats[STAT_ERROR], uint(GEOMETRY_ERROR_SUBGROUPS));
    }
    uint before_in_subgroup = subgroupExclusiveAdd(n);
    uint sums[7];
    for (uint k = 0u; k < 7u; k++) {
        sums[k] = subgroupAdd(stats[k]);
    }
    // The triangles that output any join the emit list.
    uint joins = n > 0u ? 1u : 0u;
    uint rank = subgroupExclusiveAdd(joins);
    uint joining = subgroupAdd(joins);
    uint first = 0u;
    if (subgroupElect() && joining > 0u) {
        first = atomicAdd(header.emit_count, joining);
    }
    first = subgroupBroadcastFirst(first);
    if (n > 0u) {
        emit_list[first + rank] = tri;
    }
    barrier();
    if (subgroupElect()) {
        subgroup_counts[gl_SubgroupID] = sums[STAT_OUTPUT];
        for (uint k = 0u; k < 7u; k++) {
            if (sums[k] != 0u) {
                atomicAdd(group_stats[k], sums[k]);
            }
        }
    }
    barrier();
    uint before = before_in_subgroup;
    for (uint s = 0u; s < gl_SubgroupID; s++) {
        before += subgroup_counts[s];
    }
    if (tri < pc.triangle_count) {
        counts[tri] = before << 4u | n;
    }
    if (lid < 7u && group_stats[lid] != 0u) {
        atomicAdd(header.stats[lid], group_stats[lid]);
    }
    if (lid == 0u) {
        blocks[gl_WorkGroupID.x] = group_stats[STAT_OUTPUT];
    }
}
