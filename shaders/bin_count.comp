// Binned strategy, pass 1: how many primitives each tile's list will hold
// (bin_common.glsl).
#version 460
#extension GL_GOOGLE_include_directive : require
#include "trazo_constants.glsl"
#define COMPLETION_SLOT 1
#include "bin_common.glsl"
#include "bin_walk.glsl"

void visit(uint tile, uint primitive) {
    atomicAdd(counts[tile], 1u);
}
