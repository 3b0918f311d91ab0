// The polygon inputs of the compute raster passes (bindings 0..2): the
// polygons, their points, and the pass's work items, whose meaning each
// pass gives (scanline.glsl: bands of rows; triangle_tile.glsl: tiles of a
// triangle's bounding box).

#include "polygon.glsl"

layout(std430, set = 0, binding = 0) readonly buffer Polygons {
    GpuPolygon polys[];
};
// Vertices in fixed point (1/FIXED_ONE pixel), y down.
layout(std430, set = 0, binding = 1) readonly buffer Points {
    ivec2 points[];
};
layout(std430, set = 0, binding = 2) readonly buffer Items {
    uvec4 items[];
};
