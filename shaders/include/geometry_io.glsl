// Interface of the GPU geometry stage's passes (geometry_count, _args,
// _clip, _prefix, _scan, _emit, _emit_clipped): push constants, the one
// descriptor set they share, the lists they hand on, and the precision
// switch. The Rust twins are in src/raster/geometry.rs.
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#extension GL_KHR_shader_subgroup_arithmetic : require
#extension GL_KHR_shader_subgroup_ballot : require

#ifdef GEOMETRY_F32
#define real float
#define real2 vec2
#define real3 vec3
#define real4 vec4
#else
#define real double
#define real2 dvec2
#define real3 dvec3
#define real4 dvec4
#endif

layout(local_size_x = WORKGROUP_SIZE) in;

// The Rust twin is `GeometryPush` in src/raster/geometry.rs (32 bytes).
layout(push_constant) uniform GeometryPush {
    uint triangle_count; // input mesh triangles, all objects
    uint capacity;       // output triangles the buffers hold
    uint viewer_kind;    // VIEWER_POINT or VIEWER_DIRECTION
    uint culling;        // CULL_NONE, CULL_CAMERA or CULL_SCREEN
    uint shading;        // SHADING_FLAT, SHADING_GOURAUD or SHADING_PHONG
    uint block_count;    // workgroups of the count and emit passes
    uint pad0;
    uint pad1;
} pc;

// Everything is read as 4-vectors: lavapipe loads a storage buffer lane by
// lane, so one wide load costs about what a scalar one does.

// clip_from_relative (columns 0-3), the viewer (xyz, 0), the viewport
// (x, y, width, height), then (W_MIN, 0, 0, 0): GEOMETRY_PARAM_VEC4S.
layout(std430, set = 0, binding = 0) readonly buffer Params {
    real4 params[];
};
// Per object (GEOMETRY_OBJECT_VEC4S): relative_from(transform) (columns),
// then the normal matrix (columns, (xyz, 0)).
layout(std430, set = 0, binding = 1) readonly buffer ObjectReals {
    real4 object_reals[];
};
// Per object, two words (the Rust twin is `GpuObject`, 32 bytes):
// (position_base, normal_base, normal_count, material_base), the first of
// the object's positions and normals, how many normals it has (an index
// past them means the face normal), and its material table; then
// (material_count, material, mirrored, 0): the table's length, the scene
// material past it, 1 when det(matrix) < 0.
layout(std430, set = 0, binding = 2) readonly buffer Objects {
    uvec4 objects[];
};
// Per triangle, two words (the Rust twin is `GpuInTriangle`, 32 bytes):
// object-local (p0, p1, p2, n0), (n1, n2, mesh material, object).
layout(std430, set = 0, binding = 3) readonly buffer Triangles {
    uvec4 triangles[];
};
// (x, y, z, 0) per mesh vertex and normal.
layout(std430, set = 0, binding = 4) readonly buffer Positions {
    real4 positions[];
};
layout(std430, set = 0, binding = 5) readonly buffer Normals {
    real4 normals[];
};
layout(std430, set = 0, binding = 6) readonly buffer Materials {
    uint materials[];
};
// Per input triangle: the offset of its first output triangle within its
// workgroup's, << 4, | how many it outputs (at most 8).
layout(std430, set = 0, binding = 7) buffer Counts {
    uint counts[];
};
// Per workgroup: its triangles' output count (prefix pass), then the
// exclusive prefix over the workgroups (scan pass).
layout(std430, set = 0, binding = 8) buffer Blocks {
    uint blocks[];
};
// The Rust twin is `GpuGeometryHeader` (128 bytes). The first four words
// are a VkDrawIndirectCommand for the graphics path; the `*_groups` are
// the VkDispatchIndirectCommands of the emit, clip and clipping emit
// passes.
layout(std430, set = 0, binding = 9) buffer Header {
    uint vertex_count;
    uint instance_count;
    uint first_vertex;
    uint first_instance;
    uint total;       // triangles out, even past the capacity
    uint written;     // min(total, capacity)
    uint header_pad2;
    uint header_pad3;
    // Lengths of the lists: LIST_EMIT, LIST_CLIP, LIST_EMIT_CLIPPED.
    uint list_counts[4];
    // GeometryStats: input, degenerate, culled, outside, clipped,
    // vanished, output; then the error bits.
    uint stats[8];
    uvec3 emit_groups;
    uint header_pad0;
    uvec3 clip_groups;
    uint header_pad1;
    uvec3 emit_clipped_groups;
    uint header_pad4;
} header;

#define LIST_EMIT 0
#define LIST_CLIP 1
#define LIST_EMIT_CLIPPED 2
// Set in counts[] by the clip pass: the prefix pass lists the triangle
// for the clipping emit pass.
#define CLIPPED_FLAG 0x80000000u

#include "mesh_vertex.glsl"
layout(std430, set = 0, binding = 10) writeonly buffer Vertices {
    MeshVertex vertices[];
};
// dzdx, dzdy, a0, 0: what the compute strategies bind.
layout(std430, set = 0, binding = 11) writeonly buffer Planes {
    vec4 planes[];
};
// dzdx_terms, dzdy_terms (DepthPlane's error-bound inputs).
layout(std430, set = 0, binding = 12) writeonly buffer PlaneTerms {
    vec2 plane_terms[];
};

#define STAT_INPUT 0
#define STAT_DEGENERATE 1
#define STAT_CULLED 2
#define STAT_OUTSIDE 3
#define STAT_CLIPPED 4
#define STAT_VANISHED 5
#define STAT_OUTPUT 6
// Error bits (GEOMETRY_ERROR_*); the host fails the stage on any.
#define STAT_ERROR 7
// The input triangles that output any, in no particular order (each knows
// its slots from counts[] and blocks[]): what the emit passes run on,
// those inside every clip plane, then those that crossed one.
layout(std430, set = 0, binding = 13) buffer EmitList {
    uint emit_list[];
};
layout(std430, set = 0, binding = 15) buffer EmitClippedList {
    uint emit_clipped_list[];
};
// The input triangles that cross a clip plane (the count pass's
// NEEDS_CLIPPER), in no particular order: what the clip pass runs on.
layout(std430, set = 0, binding = 14) buffer ClipList {
    uint clip_list[];
};

// Appends `tri` to list `list` (LIST_*) where `joins`, with one atomic
// per subgroup; call in uniform control flow.
void append(uint list, bool joins, uint tri) {
    uint one = joins ? 1u : 0u;
    uint rank = subgroupExclusiveAdd(one);
    uint joining = subgroupAdd(one);
    uint first = 0u;
    if (subgroupElect() && joining > 0u) {
        first = atomicAdd(header.list_counts[list], joining);
    }
    first = subgroupBroadcastFirst(first);
    if (joins) {
        if (list == LIST_EMIT) {
            emit_list[first + rank] = tri;
        } else if (list == LIST_CLIP) {
            clip_list[first + rank] = tri;
        } else {
            emit_clipped_list[first + rank] = tri;
        }
    }
}
