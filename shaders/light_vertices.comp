// Compute-path per-vertex lighting for flat and Gouraud shading: one
// invocation per soup vertex. (Flat vertices all carry their face's
// centroid and normal, so the three colours of a triangle are equal.)
#version 460
#extension GL_GOOGLE_include_directive : require
#include "trazo_constants.glsl"
#include "mesh_vertex.glsl"
#include "lighting.glsl"

layout(local_size_x = WORKGROUP_SIZE) in;

layout(std430, set = 0, binding = 2) readonly buffer Vertices {
    MeshVertex vertices[];
};
layout(std430, set = 0, binding = 3) writeonly buffer Colors {
    vec4 colors[];
};
#include "compute_push.glsl"

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= pc.count) {
        return;
    }
    MeshVertex v = vertices[i];
    colors[i] = vec4(light_point(v.world.xyz, v.normal.xyz, v.face.xyz, floatBitsToUint(v.world.w)), 1.0);
}
