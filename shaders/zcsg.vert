// Z-buffer CSG, fragment pass, vertex stage: the leaves' (and the plain
// objects') geometry-stage triangles through mesh.vert's exact viewport
// mapping, so coverage and depth are the graphics pass's. World position
// and normal travel times 1/w (perspective-correct by hand, as mesh.vert).
#version 460

layout(location = 0) in vec4 in_pos;
layout(location = 1) in vec4 in_world;
layout(location = 2) in vec4 in_normal; // w: the fragment tag's bits

layout(push_constant) uniform Push {
    vec2 center_fixed;
    float inv_half_fixed;
    uint width;
    uint layers;
} pc;

layout(location = 0) noperspective out float v_inv_w;
layout(location = 1) noperspective out vec3 v_world;
layout(location = 2) noperspective out vec3 v_normal;
layout(location = 3) flat out uint v_tag;

void main() {
    precise vec2 ndc = (in_pos.xy - pc.center_fixed) * pc.inv_half_fixed;
    gl_Position = vec4(ndc, in_pos.z, 1.0);
    float inv_w = in_pos.w;
    v_inv_w = inv_w;
    v_world = in_world.xyz * inv_w;
    v_normal = in_normal.xyz * inv_w;
    v_tag = floatBitsToUint(in_normal.w);
}
