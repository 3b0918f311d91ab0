// The walk bin_count.comp and bin_scatter.comp share: one invocation per
// work item visits every tile of its rectangle inside the current slice,
// in one flat loop (at most BIN_ITEM_TILES passes). The includer defines
// visit(uint tile, uint primitive).
layout(local_size_x = WORKGROUP_SIZE) in;

void visit(uint tile, uint primitive);

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= pc.count) {
        return;
    }
    uvec4 it = items[i];
    int tx0 = int(it.y & 0xffffu);
    int tx1 = int(it.y >> 16);
    int ty0 = max(int(it.z & 0xffffu), int(pc.tile_row0));
    int ty1 = min(int(it.z >> 16), int(pc.tile_row0 + pc.tile_rows));
    uint nx = uint(max(tx1 - tx0, 0));
    uint n = ty1 > ty0 ? nx * uint(ty1 - ty0) : 0u;
    uint tile = (uint(max(ty0, 0)) - pc.tile_row0) * pc.tiles_x + uint(tx0);
    uint col = 0u;
    for (uint k = 0u; k < n; k++) {
        visit(tile, it.x);
        tile++;
        col++;
        if (col == nx) {
            col = 0u;
            tile += pc.tiles_x - nx;
        }
    }
    record_completion();
}
