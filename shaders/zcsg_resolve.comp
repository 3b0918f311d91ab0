// Z-buffer CSG, resolve pass: per pixel, the leaf fragments are sorted
// front to back (reversed Z: larger depth first) and walked layer by layer.
// Each leaf's inside/outside state starts from its parity balance (one more
// back face than front faces behind the near plane: the view starts inside
// it) and flips at each of its fragments; fragments within their snapping
// tolerances of the layer's first (or a relative epsilon) are one layer,
// applied together (coincident faces). After each layer every tree's
// post-order program is evaluated over the leaf bitmask; the first layer where a tree's result changes is its visible
// surface, unless a plain object's fragment lies at or in front of it. The
// hit is lit with the shared lighting model, per pixel, and written into
// the target; its depth and object go to the depth buffer.
#version 460
#extension GL_GOOGLE_include_directive : require
#include "trazo_constants.glsl"
#include "lighting.glsl"
#include "zcsg.glsl"

#define MAX_LAYERS 32
#define MAX_STACK 32

layout(local_size_x = 8, local_size_y = 8) in;

layout(push_constant) uniform Push {
    uint width;
    uint height;
    uint layers;   // the list capacity (<= MAX_LAYERS)
    uint trees;    // programs in the table
    float epsilon; // relative depth within which fragments are one layer
    uint write_ids;
} pc;

layout(std430, set = 0, binding = 2) readonly buffer Counts {
    uint frag_counts[];
};
layout(std430, set = 0, binding = 3) readonly buffer Fragments {
    Fragment fragments[];
};
layout(std430, set = 0, binding = 4) readonly buffer Plain {
    uint plain[];
};
// Per tree: (first word, length, material, scene object); then the words.
layout(std430, set = 0, binding = 5) readonly buffer Programs {
    uvec4 trees[];
};
layout(std430, set = 0, binding = 6) readonly buffer Words {
    uint words[];
};
// Per pixel: (depth bits, scene object or ZCSG_PLAIN / ZCSG_NONE).
layout(std430, set = 0, binding = 7) writeonly buffer Depth {
    uvec2 depth[];
};
// x: the most fragments any pixel had.
layout(std430, set = 0, binding = 8) buffer Header {
    uint most;
};
layout(set = 0, binding = 9, rgba8) uniform image2D target;
layout(set = 0, binding = 10, r32ui) uniform writeonly uimage2D ids;

const uint ZCSG_NONE = 0xffffffffu;
const uint ZCSG_PLAIN = 0xfffffffeu;

bool leaf_in(uvec2 inside, uint l) {
    return l < 32u ? ((inside.x >> l) & 1u) != 0u : ((inside.y >> (l - 32u)) & 1u) != 0u;
}

bool evaluate(uint t, uvec2 inside) {
    uvec4 h = trees[t];
    uint stack = 0u; // bit k: entry k of the stack
    uint top = 0u;
    for (uint k = 0u; k < h.y; k++) {
        uint w = words[h.x + k];
        uint op = w >> 16;
        if (op == OP_LEAF) {
            stack |= (leaf_in(inside, w & 0xffffu) ? 1u : 0u) << top;
            top++;
        } else {
            bool b = ((stack >> (top - 1u)) & 1u) != 0u;
            bool a = ((stack >> (top - 2u)) & 1u) != 0u;
            bool r = op == OP_UNION ? (a || b) : op == OP_INTERSECTION ? (a && b) : (a && !b);
            top -= 2u;
            stack &= ~(3u << top);
            stack |= (r ? 1u : 0u) << top;
            top++;
        }
    }
    return (stack & 1u) != 0u;
}

uint results(uvec2 inside) {
    uint r = 0u;
    for (uint t = 0u; t < pc.trees; t++) {
        r |= (evaluate(t, inside) ? 1u : 0u) << t;
    }
    return r;
}

void main() {
    uvec2 g = gl_GlobalInvocationID.xy;
    if (g.x >= pc.width || g.y >= pc.height) {
        return;
    }
    uint i = g.y * pc.width + g.x;
    ivec2 px = ivec2(g);
    uint n = frag_counts[i];
    float plain_z = uintBitsToFloat(plain[i]);
    uvec2 out_depth = plain_z > 0.0 ? uvec2(floatBitsToUint(plain_z), ZCSG_PLAIN)
                                    : uvec2(0u, ZCSG_NONE);
    if (n > pc.layers) {
        // More layers than the list holds: the frame is refused.
        atomicMax(most, n);
        depth[i] = out_depth;
        return;
    }
    atomicMax(most, n);
    // Sort by depth, nearest first; ties by tag, so the order is fixed.
    uint order[MAX_LAYERS];
    for (uint k = 0u; k < n; k++) {
        uint j = k;
        Fragment f = fragments[i * pc.layers + k];
        while (j > 0u) {
            Fragment p = fragments[i * pc.layers + order[j - 1u]];
            if (p.world_z.w > f.world_z.w || (p.world_z.w == f.world_z.w && p.tag.x <= f.tag.x)) {
                break;
            }
            order[j] = order[j - 1u];
            j--;
        }
        order[j] = k;
    }
    // Each leaf's state where the view volume starts: more exits than
    // entries along the ray means it starts inside.
    int balance[64];
    for (uint l = 0u; l < 64u; l++) {
        balance[l] = 0;
    }
    for (uint k = 0u; k < n; k++) {
        uint tag = fragments[i * pc.layers + k].tag.x;
        balance[tag & TAG_LEAF] += (tag & TAG_BACK) != 0u ? 1 : -1;
    }
    uvec2 inside = uvec2(0u);
    for (uint l = 0u; l < 64u; l++) {
        if (balance[l] > 0) {
            inside[l >> 5] |= 1u << (l & 31u);
        }
    }
    uint before = results(inside);
    uint k = 0u;
    while (k < n) {
        Fragment first = fragments[i * pc.layers + order[k]];
        float z0 = first.world_z.w;
        if (z0 <= plain_z) {
            break; // a plain surface is at or in front of this layer
        }
        float tol0 = max(first.normal_tol.w, pc.epsilon * z0);
        uint end = k;
        while (end < n) {
            Fragment f = fragments[i * pc.layers + order[end]];
            if (z0 - f.world_z.w > tol0 + f.normal_tol.w) {
                break;
            }
            uint l = f.tag.x & TAG_LEAF;
            inside[l >> 5] ^= 1u << (l & 31u);
            end++;
        }
        uint after = results(inside);
        uint changed = after ^ before;
        if (changed != 0u) {
            uint t = findLSB(changed);
            // The layer's fragment of that tree with the lowest leaf.
            uint best = order[k];
            uint best_leaf = 0xffffu;
            for (uint j = k; j < end; j++) {
                uint tag = fragments[i * pc.layers + order[j]].tag.x;
                if ((tag >> TAG_TREE_SHIFT) == t && (tag & TAG_LEAF) < best_leaf) {
                    best = order[j];
                    best_leaf = tag & TAG_LEAF;
                }
            }
            Fragment f = fragments[i * pc.layers + best];
            // Entering the solid: the face seen; leaving it (the view
            // started inside): the solid's surface faces away.
            bool entering = ((after >> t) & 1u) != 0u;
            vec3 normal = entering ? f.normal_tol.xyz : -f.normal_tol.xyz;
            vec3 color = light_point(f.world_z.xyz, normal, normal, trees[t].z);
            imageStore(target, px, vec4(clamp(color, 0.0, 1.0), 1.0));
            if (pc.write_ids != 0u) {
                imageStore(ids, px, uvec4(ZCSG_NONE));
            }
            out_depth = uvec2(floatBitsToUint(f.world_z.w), trees[t].w);
            break;
        }
        before = after;
        k = end;
    }
    depth[i] = out_depth;
}
