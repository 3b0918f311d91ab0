// Shared by the two passes of the `spans` line strategy
// (src/raster/line_spans.rs): its line record and the workgroup order.
//
// Needs trazo_constants.glsl and compute_push.glsl.

// Mirrors SpanLine in line_spans.rs: a line, its algorithm and scene id,
// and where its spans' start slots begin.
struct SpanLine {
    ivec2 from;
    ivec2 to;
    uint algorithm;
    uint id;
    uint first_span; // its spans' slots: first_span .. first_span + spans
    uint spans;
};

// The work item of this invocation. The host sorts items by cost, and
// lavapipe hands each thread one contiguous block of a dispatch's
// workgroups, so physical workgroup g runs logical workgroup
// (g % LINE_STRIDE) * rows + g / LINE_STRIDE: every block then draws
// evenly from all of the sorted list. The host dispatches
// LINE_STRIDE * rows workgroups; items past pc.count return early.
uint interleaved_index() {
    uint groups = (pc.count + WORKGROUP_SIZE - 1u) / WORKGROUP_SIZE;
    uint rows = (groups + LINE_STRIDE - 1u) / LINE_STRIDE;
    uint g = gl_WorkGroupID.x;
    uint logical = (g % LINE_STRIDE) * rows + g / LINE_STRIDE;
    return logical * WORKGROUP_SIZE + gl_LocalInvocationID.x;
}
