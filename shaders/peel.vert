// Graphics-path depth peeling, vertex stage: the transparent triangles
// through mesh.vert's exact viewport mapping (same push constants), so the
// rasterizer's coverage and depth are the opaque pass's.
#version 460

layout(location = 0) in vec4 in_pos;

layout(push_constant) uniform Push {
    vec2 center_fixed;
    float inv_half_fixed;
    uint width;
} pc;

layout(location = 0) flat out uint v_triangle; // geometry-stage index

void main() {
    precise vec2 ndc = (in_pos.xy - pc.center_fixed) * pc.inv_half_fixed;
    gl_Position = vec4(ndc, in_pos.z, 1.0);
    v_triangle = uint(gl_VertexIndex) / 3u;
}
