// Z-buffer CSG, fragment pass: every fragment of every leaf is appended to
// its pixel's list (unordered; the resolve pass sorts), and the plain
// objects' nearest depth is kept by atomicMax (reversed Z: larger is
// nearer; non-negative floats order as their bits). The count goes on past
// the list's capacity, so the resolve pass sees how many layers a pixel
// needed. Each fragment also keeps how far the 1/256 px snapping of its
// triangle's vertices may have moved its depth: two leaves' coincident
// faces, tessellated and snapped apart, agree only to within that.
#version 460
#extension GL_GOOGLE_include_directive : require
#include "zcsg.glsl"

layout(push_constant) uniform Push {
    vec2 center_fixed;
    float inv_half_fixed;
    uint width;
    uint layers;
} pc;

layout(std430, set = 0, binding = 0) buffer Counts {
    uint counts[];
};
layout(std430, set = 0, binding = 1) writeonly buffer Fragments {
    Fragment fragments[];
};
layout(std430, set = 0, binding = 2) buffer Plain {
    uint plain[];
};

layout(location = 0) noperspective in float v_inv_w;
layout(location = 1) noperspective in vec3 v_world;
layout(location = 2) noperspective in vec3 v_normal;
layout(location = 3) flat in uint v_tag;

void main() {
    ivec2 px = ivec2(gl_FragCoord.xy);
    uint i = uint(px.y) * pc.width + uint(px.x);
    float z = clamp(gl_FragCoord.z, 0.0, 1.0);
    if ((v_tag & TAG_PLAIN) != 0u) {
        atomicMax(plain[i], floatBitsToUint(z));
        return;
    }
    uint k = atomicAdd(counts[i], 1u);
    if (k < pc.layers) {
        float w = 1.0 / v_inv_w;
        // Snapping moved each vertex up to 1/512 px along x and y, so the
        // depth plane by up to (|dz/dx| + |dz/dy|) / 512 here; twice that.
        float tol = fwidth(gl_FragCoord.z) / 256.0;
        fragments[i * pc.layers + k] =
            Fragment(vec4(v_world * w, z), vec4(v_normal * w, tol), uvec4(v_tag, 0u, 0u, 0u));
    }
}
