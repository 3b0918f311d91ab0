// Voxel strategies, pass 2: ray_shade.comp's shading, with a voxelised
// object's normal taken from the face code the cast pass kept (the voxel
// face the ray entered through), so its image shows the voxels' facets.
#version 460
#extension GL_GOOGLE_include_directive : require
#include "trazo_constants.glsl"
#include "lighting.glsl"
#define RAY_BINDING 2
#include "ray_scene.glsl"
#define VOXEL_BINDING 11
#include "voxel_march.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

const uint VOXEL_ITEM = 100u;

layout(std430, set = 0, binding = 9) readonly buffer States {
    RayState states[];
};
layout(set = 0, binding = 10, rgba8) uniform writeonly image2D target;

void main() {
    uvec2 g = gl_GlobalInvocationID.xy;
    if (g.x >= pc.width || g.y >= pc.slice_rows) {
        return;
    }
    uint y = pc.slice_row0 + g.y;
    ivec2 px = ivec2(g.x, y);
    RayState s = states[g.y * pc.width + g.x];
    if (s.item == 0xffffffffu) {
        imageStore(target, px, unpackUnorm4x8(pc.background));
        return;
    }
    DRay r = primary_ray(double(g.x) + 0.5LF, double(y) + 0.5LF);
    uvec4 it = items[s.item];
    vec3 normal;
    vec3 face;
    if (it.x == RAY_ITEM_TRIANGLE) {
        RayTriangle tri = triangles[it.y];
        double t;
        dvec3 w;
        triangle_hit(r, triangle_vertices(tri), 0.0LF, 1.0000000000000002LF, t, w);
        vec3 n = vec3(w.x) * vec3(tri.n0.xyz) + vec3(w.y) * vec3(tri.n1.xyz)
            + vec3(w.z) * vec3(tri.n2.xyz);
        face = vec3(tri.face.xyz);
        normal = length(n) > 0.0 ? normalize(n) : face;
    } else if (it.x == VOXEL_ITEM) {
        normal = voxel_normal(voxel_objects[it.y], s.pad & ~VOXEL_TRUNCATED);
        face = normal;
    } else {
        double t;
        dvec3 n;
        solid_first_hit(solids[it.y], r, 0.0LF, t, n);
        normal = vec3(n);
        face = normal;
    }
    vec3 p = vec3(r.origin + r.dir * s.t);
    vec3 color = light_point(p, normal, face, it.w);
    imageStore(target, px, vec4(clamp(color, 0.0, 1.0), 1.0));
}
