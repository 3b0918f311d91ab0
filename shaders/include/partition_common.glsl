// The partition traversals' shared part (Rust twins in
// src/raster/partitions.rs): the ray and result buffers, the resumable
// per-ray progress, the host's tie rule and slab clip, in f64. A port of
// src/ray/partition.rs, operation for operation, so every first hit and
// every work counter equals the host's.
//
// Each invocation runs one ray for at most `pc.budget` loop steps (charged
// conservatively: lavapipe ends an invocation's loops after 65535
// iterations in all) and then saves its progress and counts itself
// unfinished; the host dispatches passes until no ray is.

#include "trazo_constants.glsl"
#include "ray_triangle.glsl"

// Entries of the kd traversal's stack (src/constants.rs); the host refuses
// a deeper tree.
#define KD_STACK PARTITION_KD_STACK
#define NO_HIT 0xffffffffu
#define RUNNING 1u
#define DONE 2u
#define OVERFLOW 3u
// Loop steps charged per triangle test (its own loop and the shear,
// src/constants.rs) and per node or cell.
#define COST_TEST uint(PARTITION_COST_TEST)
#define COST_STEP 2u

layout(local_size_x = 64) in;

struct PartitionRay {
    dvec4 origin; // w: t_max
    dvec4 dir;
};

// The best hit so far, the work counters and where the ray stopped.
struct Progress {
    double t;
    uint tri;
    uint status;
    uint steps;
    uint tests;
    uint sp;     // kd: stack depth
    uint cursor; // next triangle of the current list
};

// The grid's 3D DDA state, or the kd traversal's current leaf.
struct Resume {
    dvec4 t_next;
    uvec4 idx; // grid: cell x, y, z, phase; kd: x = leaf node or NO_HIT
};

layout(std430, set = 0, binding = 0) readonly buffer Rays {
    PartitionRay rays[];
};
layout(std430, set = 0, binding = 1) readonly buffer Tris {
    dvec4 tri_v[]; // three a triangle
};
layout(std430, set = 0, binding = 2) buffer Progresses {
    Progress progress[];
};
layout(std430, set = 0, binding = 3) buffer Resumes {
    Resume resume[];
};
layout(std430, set = 0, binding = 4) buffer StackRanges {
    dvec2 stack_range[]; // KD_STACK a ray
};
layout(std430, set = 0, binding = 5) buffer StackNodes {
    uint stack_node[];
};
layout(std430, set = 0, binding = 6) buffer Counters {
    uint unfinished[]; // one a pass
};
// The structure's box (already grown on the host) and grid resolution.
layout(std430, set = 0, binding = 7) readonly buffer Structure {
    dvec4 bounds_lo;
    dvec4 bounds_hi;
    uvec4 grid_res;
};

// The structure's index lists (cells' or leaves' triangles in turn), split
// over PARTITION_LIST_CHUNKS bindings of 2^pc.list_shift entries each, as
// one binding is limited to maxStorageBufferRange.
#if PARTITION_LIST_CHUNKS != 4
#error "partition_common.glsl declares four list bindings"
#endif
layout(std430, set = 0, binding = 10) readonly buffer Items0 {
    uint items0[];
};
layout(std430, set = 0, binding = 11) readonly buffer Items1 {
    uint items1[];
};
layout(std430, set = 0, binding = 12) readonly buffer Items2 {
    uint items2[];
};
layout(std430, set = 0, binding = 13) readonly buffer Items3 {
    uint items3[];
};

layout(push_constant) uniform PartitionPush {
    uint ray_count;
    uint budget;
    uint pass;
    uint first; // 1 on a batch's first pass
    uint tri_count;
    uint list_shift; // log2 of the entries in one list binding
    uint node_shift; // log2 of the node records in one node binding
} pc;

// Entry k of the index lists.
uint list_item(uint k) {
    uint c = k >> pc.list_shift;
    uint o = k - (c << pc.list_shift);
    if (c == 0u) {
        return items0[o];
    }
    if (c == 1u) {
        return items1[o];
    }
    if (c == 2u) {
        return items2[o];
    }
    return items3[o];
}

dvec3[3] tri(uint i) {
    return dvec3[3](tri_v[3u * i].xyz, tri_v[3u * i + 1u].xyz, tri_v[3u * i + 2u].xyz);
}

// partition::consider: test triangle i, keep it when it beats the best by
// the tie rule (smallest t, then lowest index).
void consider(DRay r, uint i, double t_max, inout Progress s) {
    double limit = s.tri == NO_HIT ? t_max : next_up(s.t);
    double t;
    dvec3 w;
    if (triangle_hit(r, tri(i), 0.0LF, limit, t, w)) {
        if (s.tri == NO_HIT || t < s.t || (t == s.t && i < s.tri)) {
            s.t = t;
            s.tri = i;
        }
    }
    s.tests += 1u;
}

// partition::margin.
double margin(double t) {
    return 1.0e-9LF * max(abs(t), 1.0e-12LF);
}

// Aabb::clip: the ray's parameter range in the box, as the host computes
// it (1 / d, then a product; a zero component gives infinities, and 0 * inf
// sets no limit).
bool clip(DRay r, double t_max, out double t0, out double t1) {
    t0 = 0.0LF;
    t1 = t_max;
    const double inf = packDouble2x32(uvec2(0u, 0x7ff00000u));
    for (int a = 0; a < 3; ++a) {
        double o = r.origin[a];
        double d = r.dir[a];
        precise double ta;
        precise double tb;
        bool nan_a = false;
        bool nan_b = false;
        if (d != 0.0LF) {
            precise double inv = 1.0LF / d;
            ta = (bounds_lo[a] - o) * inv;
            tb = (bounds_hi[a] - o) * inv;
        } else {
            bool neg = (unpackDouble2x32(d).y & 0x80000000u) != 0u;
            double la = bounds_lo[a] - o;
            double lb = bounds_hi[a] - o;
            nan_a = la == 0.0LF;
            nan_b = lb == 0.0LF;
            ta = ((la < 0.0LF) != neg) ? -inf : inf;
            tb = ((lb < 0.0LF) != neg) ? -inf : inf;
        }
        if (!nan_a && !nan_b && ta > tb) {
            double x = ta;
            ta = tb;
            tb = x;
        }
        if (!nan_a) {
            t0 = max(t0, ta);
        }
        if (!nan_b) {
            t1 = min(t1, tb);
        }
    }
    return t0 <= t1;
}

DRay load_ray(uint i) {
    return DRay(rays[i].origin.xyz, rays[i].dir.xyz);
}

// Progress at the start of a pass: fresh on the batch's first pass.
Progress begin(uint i) {
    if (pc.first != 0u) {
        return Progress(0.0LF, NO_HIT, RUNNING, 0u, 0u, 0u, 0u);
    }
    return progress[i];
}

void finish(uint i, Progress s) {
    s.status = DONE;
    progress[i] = s;
}

void suspend(uint i, Progress s) {
    progress[i] = s;
    atomicAdd(unfinished[pc.pass], 1u);
}
