// After the last transparent layer (both GPU paths): every pixel where a
// layer was folded becomes clamp(acc + T I_opaque), I_opaque being what the
// opaque pass left in the target (its 8-bit colour, or the background),
// with alpha 1. The layer buffer then holds the first layer past the
// bound: each pixel that still has one is counted, never silently lost.
#version 460
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#include "trazo_constants.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

layout(std430, set = 0, binding = 0) readonly buffer Acc {
    vec4 acc[];
};
layout(std430, set = 0, binding = 1) readonly buffer Through {
    vec4 through[];
};
layout(std430, set = 0, binding = 2) readonly buffer Layer {
    uint64_t layer[];
};
layout(std430, set = 0, binding = 3) buffer Overflow {
    uint overflowed;
};
layout(set = 0, binding = 4, rgba8) uniform image2D target;
#include "compute_push.glsl"

void main() {
    ivec2 px = ivec2(gl_GlobalInvocationID.xy) + ivec2(0, int(pc.slice_row0));
    int i = slice_index(px.x, px.y);
    if (i < 0) {
        return;
    }
    if (layer[i] != ~uint64_t(0)) {
        atomicAdd(overflowed, 1u);
    }
    vec4 t = through[i];
    if (t.w != 0.0) {
        return;
    }
    vec3 back = imageLoad(target, px).rgb;
    imageStore(target, px, vec4(clamp(acc[i].rgb + t.rgb * back, 0.0, 1.0), 1.0));
}
