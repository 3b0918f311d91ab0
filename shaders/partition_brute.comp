// Brute force over every triangle (Triangles::brute_force), resumable: each
// pass tests as many triangles as the loop budget allows.
#version 460
#extension GL_GOOGLE_include_directive : require
#include "partition_common.glsl"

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
    uint spent = 0u;
    while (true) {
        if (s.cursor >= pc.tri_count) {
            finish(i, s);
            return;
        }
        if (spent + COST_TEST > pc.budget) {
            suspend(i, s);
            return;
        }
        spent += COST_TEST;
        consider(r, s.cursor, t_max, s);
        s.cursor += 1u;
    }
}
