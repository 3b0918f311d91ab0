// The uniform grid by 3D DDA (Grid::first_hit), resumable: the cell, the
// next crossings and the position in the cell's list are saved when the
// loop budget runs out.
#version 460
#extension GL_GOOGLE_include_directive : require
#include "partition_common.glsl"

// Per cell: the first index into the lists (`list_item`); one more at the
// end.
layout(std430, set = 0, binding = 8) readonly buffer CellOffsets {
    uint cell_first[];
};

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= pc.ray_count) {
        return;
    }
    Progress s = begin(i);
    if (s.status != RUNNING) {
        return;
    }
    DRay r = load_ray(i);
    double t_max = rays[i].origin.w;
    double t_enter;
    double t_exit;
    if (!clip(r, t_max, t_enter, t_exit)) {
        finish(i, s);
        return;
    }
    uvec3 res = grid_res.xyz;
    precise dvec3 size = max(bounds_hi.xyz - bounds_lo.xyz, dvec3(1.0e-12LF));
    precise dvec3 cell = size / dvec3(res);
    precise dvec3 p = r.origin + r.dir * t_enter;
    ivec3 step = ivec3(0);
    precise dvec3 t_delta = dvec3(packDouble2x32(uvec2(0u, 0x7ff00000u)));
    precise dvec3 t_next = t_delta;
    uvec3 idx;
    for (int a = 0; a < 3; ++a) {
        double c = min(max(floor((p[a] - bounds_lo[a]) / cell[a]), 0.0LF), double(res[a] - 1u));
        idx[a] = uint(c);
        double d = r.dir[a];
        if (d > 0.0LF) {
            step[a] = 1;
            t_next[a] = (bounds_lo[a] + double(idx[a] + 1u) * cell[a] - r.origin[a]) / d;
            t_delta[a] = cell[a] / d;
        } else if (d < 0.0LF) {
            step[a] = -1;
            t_next[a] = (bounds_lo[a] + double(idx[a]) * cell[a] - r.origin[a]) / d;
            t_delta[a] = -cell[a] / d;
        }
    }
    // Phase 0: entering idx's cell; 1: testing its list from s.cursor.
    uint phase = 0u;
    if (pc.first == 0u) {
        t_next = resume[i].t_next.xyz;
        idx = resume[i].idx.xyz;
        phase = resume[i].idx.w;
    }
    uint spent = 0u;
    while (true) {
        if (spent + COST_TEST > pc.budget) {
            resume[i] = Resume(dvec4(t_next, 0.0LF), uvec4(idx, phase));
            suspend(i, s);
            return;
        }
        uint ci = (idx.z * res.y + idx.y) * res.x + idx.x;
        if (phase == 0u) {
            spent += COST_STEP;
            s.steps += 1u;
            s.cursor = 0u;
            phase = 1u;
            continue;
        }
        uint k = cell_first[ci] + s.cursor;
        if (k < cell_first[ci + 1u]) {
            spent += COST_TEST;
            consider(r, list_item(k), t_max, s);
            s.cursor += 1u;
            continue;
        }
        spent += COST_STEP;
        int a = t_next.x <= t_next.y && t_next.x <= t_next.z ? 0 : (t_next.y <= t_next.z ? 1 : 2);
        double cell_exit = min(t_next[a], t_exit);
        if (s.tri != NO_HIT && s.t + margin(s.t) < cell_exit) {
            break;
        }
        if (t_next[a] > t_exit + margin(t_exit)) {
            break;
        }
        int n = int(idx[a]) + step[a];
        if (n < 0 || n >= int(res[a])) {
            break;
        }
        idx[a] = uint(n);
        t_next[a] += t_delta[a];
        phase = 0u;
    }
    finish(i, s);
}
