// Graphics-path depth peeling, fragment stage: the pipeline's GREATER test
// against the opaque pass's depth (read-only, before the shader:
// early_fragment_tests) keeps the fragments nearer than the opaque
// surface; of those, the ones behind the previous layer (key greater than
// its key) compete by 64-bit atomicMin of (~depth bits << 32 | triangle),
// the compute path's key, so the nearest wins and an exact depth tie goes
// to the lower index. The layer is then shaded by shade_layer.comp.
#version 460
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#extension GL_EXT_shader_atomic_int64 : require

layout(early_fragment_tests) in;

layout(push_constant) uniform Push {
    vec2 center_fixed;
    float inv_half_fixed;
    uint width;
} pc;

layout(std430, set = 0, binding = 0) buffer Layer {
    uint64_t layer[];
};
layout(std430, set = 0, binding = 1) readonly buffer Previous {
    uint64_t previous[];
};

layout(location = 0) flat in uint v_triangle;

void main() {
    ivec2 px = ivec2(gl_FragCoord.xy);
    int i = px.y * int(pc.width) + px.x;
    float z = clamp(gl_FragCoord.z, 0.0, 1.0);
    uint64_t word = (uint64_t(~floatBitsToUint(z)) << 32) | uint64_t(v_triangle);
    if (word > previous[i]) {
        atomicMin(layer[i], word);
    }
}
