// Binned strategy, pass 3: appends each primitive to the lists of the tiles
// it was counted in (bin_common.glsl). The lists' order is the atomics'
// order; the fine pass does not depend on it (it keeps the largest scene
// id, or the nearest depth|id, per pixel in a register).
#version 460
#extension GL_GOOGLE_include_directive : require
#include "trazo_constants.glsl"
#define COMPLETION_SLOT 3
#include "bin_common.glsl"
#include "bin_walk.glsl"

void visit(uint tile, uint primitive) {
    uint at = offsets[tile] + blocks[tile / BIN_SCAN_BLOCK] + atomicAdd(cursor[tile], 1u);
    if (at < pc.capacity) {
        entries[at] = primitive;
    }
}
