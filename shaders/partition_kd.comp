// A kd-tree (SAH or median splits) or an octree stored as three binary
// levels a level (KdTree::first_hit): near-to-far with an explicit stack of
// (node, t range), resumable: the stack and the position in the current
// leaf are saved when the loop budget runs out.
#version 460
#extension GL_GOOGLE_include_directive : require
#include "partition_common.glsl"

// Node records (Flat's), over PARTITION_NODE_CHUNKS bindings of
// 2^pc.node_shift records each: inner: x = the child below the plane,
// y = the child above | axis << PARTITION_AXIS_SHIFT, zw = the plane's f64
// bits; leaf: x = first index into the lists (`list_item`), y = count |
// PARTITION_LEAF << PARTITION_AXIS_SHIFT.
#if PARTITION_NODE_CHUNKS != 2
#error "partition_kd.comp declares two node bindings"
#endif
layout(std430, set = 0, binding = 8) readonly buffer Nodes0 {
    uvec4 nodes0[];
};
layout(std430, set = 0, binding = 9) readonly buffer Nodes1 {
    uvec4 nodes1[];
};

#define CHILD_MASK ((1u << PARTITION_AXIS_SHIFT) - 1u)

uvec4 node_record(uint i) {
    uint c = i >> pc.node_shift;
    uint o = i - (c << pc.node_shift);
    if (c == 0u) {
        return nodes0[o];
    }
    return nodes1[o];
}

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
    double t0;
    double t1;
    if (!clip(r, t_max, t0, t1)) {
        finish(i, s);
        return;
    }
    dvec2 range[KD_STACK];
    uint node_at[KD_STACK];
    uint sp = 0u;
    uint leaf = NO_HIT;
    uint base = i * KD_STACK;
    if (pc.first != 0u) {
        range[0] = dvec2(t0, t1);
        node_at[0] = 0u;
        sp = 1u;
    } else {
        sp = s.sp;
        leaf = resume[i].idx.x;
        for (uint k = 0u; k < sp; ++k) {
            range[k] = stack_range[base + k];
            node_at[k] = stack_node[base + k];
        }
    }
    uint spent = sp;
    while (true) {
        if (spent + COST_TEST > pc.budget) {
            for (uint k = 0u; k < sp; ++k) {
                stack_range[base + k] = range[k];
                stack_node[base + k] = node_at[k];
            }
            s.sp = sp;
            resume[i].idx = uvec4(leaf, 0u, 0u, 0u);
            suspend(i, s);
            return;
        }
        if (leaf != NO_HIT) {
            uvec4 n = node_record(leaf);
            if (s.cursor < (n.y & CHILD_MASK)) {
                spent += COST_TEST;
                consider(r, list_item(n.x + s.cursor), t_max, s);
                s.cursor += 1u;
                continue;
            }
            leaf = NO_HIT;
        }
        if (sp == 0u) {
            break;
        }
        spent += COST_STEP;
        sp -= 1u;
        uint node = node_at[sp];
        double lo = range[sp].x;
        double hi = range[sp].y;
        if (s.tri != NO_HIT && s.t + margin(s.t) < lo) {
            continue;
        }
        s.steps += 1u;
        uvec4 n = node_record(node);
        uint axis = n.y >> PARTITION_AXIS_SHIFT;
        if (axis == uint(PARTITION_LEAF)) {
            leaf = node;
            s.cursor = 0u;
            continue;
        }
        if (sp + 2u > KD_STACK) {
            s.status = OVERFLOW;
            progress[i] = s;
            return;
        }
        double at = packDouble2x32(n.zw);
        double o = r.origin[axis];
        double d = r.dir[axis];
        bool below_first = o < at || (o == at && d <= 0.0LF);
        uint near = below_first ? n.x : (n.y & CHILD_MASK);
        uint far = below_first ? (n.y & CHILD_MASK) : n.x;
        if (d == 0.0LF) {
            range[sp] = dvec2(lo, hi);
            node_at[sp] = near;
            sp += 1u;
            continue;
        }
        precise double t_split = (at - o) / d;
        if (t_split > hi + margin(hi) || t_split < 0.0LF) {
            range[sp] = dvec2(lo, hi);
            node_at[sp] = near;
            sp += 1u;
        } else if (t_split < lo - margin(lo)) {
            range[sp] = dvec2(lo, hi);
            node_at[sp] = far;
            sp += 1u;
        } else {
            range[sp] = dvec2(min(t_split, hi), hi);
            node_at[sp] = far;
            range[sp + 1u] = dvec2(lo, max(t_split, lo));
            node_at[sp + 1u] = near;
            sp += 2u;
        }
    }
    finish(i, s);
}
