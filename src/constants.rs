//! Constants shared by the Rust host and the GLSL shaders.
//!
//! This file is the single definition: `build.rs` `include!`s it to write the
//! `trazo_constants.glsl` header that every shader includes, and the runtime
//! shader compiler prepends the same header, so host and GPU cannot drift.

/// Sub-pixel precision of vertex snapping (lavapipe's `subPixelPrecisionBits`).
pub const SUBPIXEL_BITS: u32 = 8;
/// One pixel in fixed point.
pub const FIXED_ONE: i32 = 1 << SUBPIXEL_BITS;
/// Workgroup size (x) of every 1D compute dispatch.
pub const WORKGROUP_SIZE: u32 = 64;

/// Rows of pixels one resolve invocation colours (its workgroup is
/// WORKGROUP_SIZE pixels wide): lavapipe pays a fixed cost per workgroup,
/// and one workgroup per 8x8 pixels made the resolve of an empty 512x512
/// frame cost several times the pipeline's whole frame.
pub const RESOLVE_ROWS: u32 = 16;
/// Scanlines per compute polygon work item: edges are set up once per band
/// and then stepped incrementally (edge coherence) within it.
pub const BAND_ROWS: u32 = 16;
/// Columns of one compute polygon work item: spans are filled in chunks so
/// no invocation loops too long (see `LOOP_BUDGET`).
pub const FILL_CHUNK: u32 = 4096;
/// Loop iterations one compute invocation may run. llvmpipe (lavapipe)
/// silently ends every loop of an invocation once 65535 iterations have
/// run in total (`LP_MAX_TGSI_LOOP_ITERATIONS`), so work items are sized on
/// the host to stay below this, with a margin. Host-side only.
pub const LOOP_BUDGET: u64 = 60_000;
/// Pixels per span of the `spans` line strategy: a long line is cut into
/// spans of this many steps that run in parallel, each from its own start
/// state (src/raster/line_spans.rs).
pub const LINE_SPAN: u32 = 32;
/// Strata of the `spans` pass's workgroup order: physical workgroup g runs
/// logical workgroup (g % LINE_STRIDE) * rows + g / LINE_STRIDE, so each
/// contiguous block of workgroups that lavapipe hands one thread samples
/// the whole (sorted) span list evenly.
pub const LINE_STRIDE: u32 = 16;
/// Most edge crossings one scanline of one polygon may have in the compute
/// fill; polygons are limited to this many points so it cannot overflow.
pub const MAX_POLYGON_POINTS: u32 = 256;
/// Side in pixels of a binned-strategy tile: its fine pass runs one
/// workgroup of BIN_TILE x BIN_TILE invocations, one per pixel.
pub const BIN_TILE: u32 = 8;
/// Tiles one invocation of the binned strategy's first scan pass sums; a
/// 16384-pixel-square target (2^22 tiles) has 1024 such blocks, which the
/// second scan pass walks in one invocation.
pub const BIN_SCAN_BLOCK: u32 = 4096;
/// Most tiles one binning work item (a primitive's bounding box, or a band
/// of its rows) walks, far below lavapipe's loop limit.
pub const BIN_ITEM_TILES: u32 = 16384;
/// The binned strategy's grid buffer (`bin_common.glsl`): words
/// 0..BIN_GRID_RUN_WORDS are one binning run's (its fine dispatch and the
/// sizes that made it) and are cleared before each run; the frame's
/// totals follow: fine work items dispatched, and runs whose lists
/// outgrew the entry buffer (never, as the host sizes it).
pub const BIN_GRID_RUN_WORDS: u32 = 8;
pub const BIN_GRID_FINE_ITEMS: u32 = 8;
pub const BIN_GRID_OVERFLOW: u32 = 9;
pub const BIN_GRID_WORDS: u32 = 10;
/// Line algorithm codes, as stored in the compute path's line buffer.
pub const ALGO_BRESENHAM: u32 = 0;
pub const ALGO_BRESENHAM_CLASSIC: u32 = 1;
pub const ALGO_BRESENHAM_FLOAT: u32 = 2;
pub const ALGO_DDA: u32 = 3;
/// Fill rule codes.
pub const RULE_EVEN_ODD: u32 = 0;
pub const RULE_NON_ZERO: u32 = 1;
/// Light kind codes, as stored in the lighting buffer.
pub const LIGHT_DIRECTIONAL: u32 = 0;
pub const LIGHT_POINT: u32 = 1;
pub const LIGHT_SPOT: u32 = 2;
/// Shading model codes (the `SHADING_MODEL` define of the 3D shaders).
pub const SHADING_FLAT: u32 = 0;
pub const SHADING_GOURAUD: u32 = 1;
pub const SHADING_PHONG: u32 = 2;
/// Specular form codes (the `SPECULAR_FORM` define): Blinn's (N.H)^ns or
/// Phong's (R.V)^ns.
pub const SPECULAR_BLINN: u32 = 0;
pub const SPECULAR_PHONG: u32 = 1;
/// Binding numbers of the lighting and material buffers in every 3D shader
/// that lights (the shared `lighting.glsl` declares them); each shader's
/// own bindings follow.
pub const LIGHTS_BINDING: u32 = 0;
pub const MATERIALS_BINDING: u32 = 1;
/// Texture sampling (`texture.glsl`): a material without a texture (GLSL:
/// `0xffffffffu`), and the mode bits of one with a texture.
pub const TEXTURE_NONE: u32 = u32::MAX;
pub const TEXTURE_BILINEAR: u32 = 1;
pub const TEXTURE_MIPMAPS: u32 = 2;
/// Push-constant flag of the 3D compute passes: the depth plane's
/// multiply-adds are fused, as llvmpipe fuses them on an FMA host.
pub const DEPTH_FLAG_FUSED: u32 = 1;
/// Push-constant flag of the 3D shading pass: write each pixel's visible
/// triangle to the target's id image.
pub const FLAG_WRITE_IDS: u32 = 2;
/// Marks "no triangle" in the per-pixel id outputs of every path (GLSL:
/// `0xffffffffu`, the visibility buffer's cleared low word).
pub const NO_TRIANGLE: u32 = u32::MAX;
/// Culling codes of the GPU geometry stage (`scene::space::Culling`).
pub const CULL_NONE: u32 = 0;
pub const CULL_CAMERA: u32 = 1;
pub const CULL_SCREEN: u32 = 2;
/// Viewer codes of the GPU geometry stage (`geom::camera::Viewer`): a
/// centre of projection, or a direction toward the viewer.
pub const VIEWER_POINT: u32 = 0;
pub const VIEWER_DIRECTION: u32 = 1;
/// Most vertices a triangle has after homogeneous clipping: three, plus one
/// per plane (six view-volume planes and the w guard plane).
pub const CLIP_MAX_VERTICES: u32 = 10;
/// 4-vectors of reals (f64, or f32 in the f32 variant) per object of the
/// GPU geometry stage: the object -> camera-relative matrix (4 columns),
/// then the normal matrix (3 columns, each (x, y, z, 0)).
pub const GEOMETRY_OBJECT_VEC4S: u32 = 7;
/// 4-vectors of reals of the GPU geometry stage's scene parameters:
/// clip_from_relative (4 columns), the viewer (x, y, z, 0), the viewport
/// (x, y, width, height), (W_MIN, 0, 0, 0).
pub const GEOMETRY_PARAM_VEC4S: u32 = 7;
/// Error bits of the GPU geometry stage: a clipped polygon outgrew
/// CLIP_MAX_VERTICES (rounding broke its convexity), or the emit pass
/// output another number of triangles than the count pass counted.
pub const GEOMETRY_ERROR_CLIP: u32 = 1;
pub const GEOMETRY_ERROR_RECOUNT: u32 = 2;
/// ... or a subgroup did not hold consecutive invocations (the count pass's
/// prefix sums assume they do).
pub const GEOMETRY_ERROR_SUBGROUPS: u32 = 4;

/// The ray caster (`rays`): intervals one CSG operand's list holds along a
/// ray, and operand lists on the evaluation stack. Trees that could need
/// more are refused on the host (`raster::rays`), never cut short.
pub const RAY_SPANS: u32 = 16;
pub const RAY_STACK: u32 = 8;
/// Ray-caster item kinds: a triangle, a solid (a CSG program), or a box
/// bounding the items that follow it (skipped together when a ray misses).
pub const RAY_ITEM_TRIANGLE: u32 = 0;
pub const RAY_ITEM_SOLID: u32 = 1;
pub const RAY_ITEM_BOUNDS: u32 = 2;
/// Bits of the ray caster's per-dispatch `first` word: the slice's first
/// dispatch, and a run of solids (else of mesh triangles).
pub const RAY_WALK_FIRST: u32 = 1;
pub const RAY_WALK_SOLIDS: u32 = 2;
/// Most triangles of one mesh under a leaf box of the ray caster's
/// hierarchy (12 was fastest on lavapipe for teapot.toml, against 6 and 32).
pub const RAY_GROUP: usize = 12;
/// Children a box of the ray caster's mesh hierarchy splits into.
pub const RAY_FANOUT: usize = 8;
/// CSG program codes: a primitive leaf, or an operation on the top two
/// lists of the stack.
pub const RAY_LEAF_SPHERE: u32 = 0;
pub const RAY_LEAF_BOX: u32 = 1;
pub const RAY_LEAF_CYLINDER: u32 = 2;
pub const RAY_LEAF_CONE: u32 = 3;
pub const RAY_LEAF_HALF_SPACE: u32 = 4;
pub const RAY_LEAF_TORUS: u32 = 5;
/// A closed mesh leaf: its triangles are a range of the triangle buffer,
/// placed camera-relative (`ray::mesh_leaf`).
pub const RAY_LEAF_MESH: u32 = 6;
/// Crossings a mesh leaf keeps along one ray (a convex mesh has two, four
/// where a ray grazes a silhouette; pack refuses meshes that could need more).
pub const RAY_MESH_CROSSINGS: u32 = 2 * RAY_SPANS + 4;
pub const RAY_OP_UNION: u32 = 16;
pub const RAY_OP_INTERSECTION: u32 = 17;
pub const RAY_OP_DIFFERENCE: u32 = 18;
/// The ray caster's per-pixel "no hit" item (GLSL: `0xffffffffu`).
pub const RAY_NO_ITEM: u32 = u32::MAX;
/// Circle algorithms (`CircleAlgorithm::code`).
pub const CIRCLE_EXPLICIT: u32 = 0;
pub const CIRCLE_DDA: u32 = 1;
pub const CIRCLE_MIDPOINT: u32 = 2;
/// Fractional bits of the DDA circle's fixed-point position.
pub const CIRCLE_DDA_BITS: u32 = 16;

/// The partition traversals (`raster::partitions`, `partition_*.comp`):
/// entries of the kd traversal's stack (a deeper tree is refused on the
/// host), loop steps charged per triangle test, and the storage-buffer
/// bindings one structure's index lists may span (one binding is limited
/// to maxStorageBufferRange: 128 MiB on lavapipe, less than the lists of a
/// median-split tree over a million triangles).
pub const PARTITION_KD_STACK: u32 = 32;
pub const PARTITION_COST_TEST: u32 = 5;
pub const PARTITION_LIST_CHUNKS: u32 = 4;
/// ... and the bindings a kd-tree's or octree's node records may span.
pub const PARTITION_NODE_CHUNKS: u32 = 2;
/// A flattened tree node's axis sits above this bit of its second word
/// (`ray::partition::FlatKind::Tree`); a leaf's axis is PARTITION_LEAF.
pub const PARTITION_AXIS_SHIFT: u32 = 30;
pub const PARTITION_LEAF: u32 = 3;

/// The `#define` block for GLSL: one line per constant above.
pub fn glsl_header() -> String {
    let items: &[(&str, i64)] = &[
        ("SUBPIXEL_BITS", SUBPIXEL_BITS as i64),
        ("FIXED_ONE", FIXED_ONE as i64),
        ("WORKGROUP_SIZE", WORKGROUP_SIZE as i64),
        ("RESOLVE_ROWS", RESOLVE_ROWS as i64),
        ("BAND_ROWS", BAND_ROWS as i64),
        ("FILL_CHUNK", FILL_CHUNK as i64),
        ("MAX_POLYGON_POINTS", MAX_POLYGON_POINTS as i64),
        ("BIN_TILE", BIN_TILE as i64),
        ("BIN_SCAN_BLOCK", BIN_SCAN_BLOCK as i64),
        ("BIN_ITEM_TILES", BIN_ITEM_TILES as i64),
        ("BIN_GRID_RUN_WORDS", BIN_GRID_RUN_WORDS as i64),
        ("BIN_GRID_FINE_ITEMS", BIN_GRID_FINE_ITEMS as i64),
        ("BIN_GRID_OVERFLOW", BIN_GRID_OVERFLOW as i64),
        ("BIN_GRID_WORDS", BIN_GRID_WORDS as i64),
        ("LINE_SPAN", LINE_SPAN as i64),
        ("LINE_STRIDE", LINE_STRIDE as i64),
        ("ALGO_BRESENHAM", ALGO_BRESENHAM as i64),
        ("ALGO_BRESENHAM_CLASSIC", ALGO_BRESENHAM_CLASSIC as i64),
        ("ALGO_BRESENHAM_FLOAT", ALGO_BRESENHAM_FLOAT as i64),
        ("ALGO_DDA", ALGO_DDA as i64),
        ("RULE_EVEN_ODD", RULE_EVEN_ODD as i64),
        ("RULE_NON_ZERO", RULE_NON_ZERO as i64),
        ("LIGHT_DIRECTIONAL", LIGHT_DIRECTIONAL as i64),
        ("LIGHT_POINT", LIGHT_POINT as i64),
        ("LIGHT_SPOT", LIGHT_SPOT as i64),
        ("SHADING_FLAT", SHADING_FLAT as i64),
        ("SHADING_GOURAUD", SHADING_GOURAUD as i64),
        ("SHADING_PHONG", SHADING_PHONG as i64),
        ("SPECULAR_BLINN", SPECULAR_BLINN as i64),
        ("SPECULAR_PHONG", SPECULAR_PHONG as i64),
        ("LIGHTS_BINDING", LIGHTS_BINDING as i64),
        ("MATERIALS_BINDING", MATERIALS_BINDING as i64),
        ("TEXTURE_BILINEAR", TEXTURE_BILINEAR as i64),
        ("TEXTURE_MIPMAPS", TEXTURE_MIPMAPS as i64),
        ("DEPTH_FLAG_FUSED", DEPTH_FLAG_FUSED as i64),
        ("FLAG_WRITE_IDS", FLAG_WRITE_IDS as i64),
        ("CULL_NONE", CULL_NONE as i64),
        ("CULL_CAMERA", CULL_CAMERA as i64),
        ("CULL_SCREEN", CULL_SCREEN as i64),
        ("VIEWER_POINT", VIEWER_POINT as i64),
        ("VIEWER_DIRECTION", VIEWER_DIRECTION as i64),
        ("CLIP_MAX_VERTICES", CLIP_MAX_VERTICES as i64),
        ("GEOMETRY_OBJECT_VEC4S", GEOMETRY_OBJECT_VEC4S as i64),
        ("GEOMETRY_PARAM_VEC4S", GEOMETRY_PARAM_VEC4S as i64),
        ("GEOMETRY_ERROR_CLIP", GEOMETRY_ERROR_CLIP as i64),
        ("GEOMETRY_ERROR_RECOUNT", GEOMETRY_ERROR_RECOUNT as i64),
        ("GEOMETRY_ERROR_SUBGROUPS", GEOMETRY_ERROR_SUBGROUPS as i64),
        ("RAY_SPANS", RAY_SPANS as i64),
        ("RAY_STACK", RAY_STACK as i64),
        ("RAY_ITEM_TRIANGLE", RAY_ITEM_TRIANGLE as i64),
        ("RAY_ITEM_SOLID", RAY_ITEM_SOLID as i64),
        ("RAY_ITEM_BOUNDS", RAY_ITEM_BOUNDS as i64),
        ("RAY_WALK_FIRST", RAY_WALK_FIRST as i64),
        ("RAY_WALK_SOLIDS", RAY_WALK_SOLIDS as i64),
        ("RAY_LEAF_SPHERE", RAY_LEAF_SPHERE as i64),
        ("RAY_LEAF_BOX", RAY_LEAF_BOX as i64),
        ("RAY_LEAF_CYLINDER", RAY_LEAF_CYLINDER as i64),
        ("RAY_LEAF_CONE", RAY_LEAF_CONE as i64),
        ("RAY_LEAF_HALF_SPACE", RAY_LEAF_HALF_SPACE as i64),
        ("RAY_LEAF_TORUS", RAY_LEAF_TORUS as i64),
        ("RAY_LEAF_MESH", RAY_LEAF_MESH as i64),
        ("RAY_MESH_CROSSINGS", RAY_MESH_CROSSINGS as i64),
        ("RAY_OP_UNION", RAY_OP_UNION as i64),
        ("RAY_OP_INTERSECTION", RAY_OP_INTERSECTION as i64),
        ("RAY_OP_DIFFERENCE", RAY_OP_DIFFERENCE as i64),
        ("CIRCLE_EXPLICIT", CIRCLE_EXPLICIT as i64),
        ("CIRCLE_DDA", CIRCLE_DDA as i64),
        ("CIRCLE_MIDPOINT", CIRCLE_MIDPOINT as i64),
        ("CIRCLE_DDA_BITS", CIRCLE_DDA_BITS as i64),
        ("PARTITION_KD_STACK", PARTITION_KD_STACK as i64),
        ("PARTITION_COST_TEST", PARTITION_COST_TEST as i64),
        ("PARTITION_LIST_CHUNKS", PARTITION_LIST_CHUNKS as i64),
        ("PARTITION_NODE_CHUNKS", PARTITION_NODE_CHUNKS as i64),
        ("PARTITION_AXIS_SHIFT", PARTITION_AXIS_SHIFT as i64),
        ("PARTITION_LEAF", PARTITION_LEAF as i64),
    ];
    let mut s = String::from("// Generated from src/constants.rs; do not edit.\n");
    for (name, value) in items {
        s.push_str(&format!("#define {name} {value}\n"));
    }
    s
}
