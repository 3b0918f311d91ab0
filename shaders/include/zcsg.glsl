// Z-buffer CSG: one leaf fragment as the fragment pass stores it (the Rust
// side packs the tags in src/raster/zcsg.rs).
struct Fragment {
    vec4 world_z;    // xyz: camera-relative world position; w: window depth
    vec4 normal_tol; // xyz: interpolated normal, facing the viewer's side
                     // of the face; w: how far snapping may have moved z
    uvec4 tag;       // x: the tag; yzw: unused
};

// Tag bits: the leaf (0..63, over the frame's trees), back-facing, a plain
// object's triangle, and the tree's slot in the program table.
const uint TAG_LEAF = 0x3fu;
const uint TAG_BACK = 0x40u;
const uint TAG_PLAIN = 0x80u;
const uint TAG_TREE_SHIFT = 8u;

// Program words: op << 16 | leaf.
const uint OP_LEAF = 0u;
const uint OP_UNION = 1u;
const uint OP_INTERSECTION = 2u;
const uint OP_DIFFERENCE = 3u;
