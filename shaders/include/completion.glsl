// Completion counters: how a compute raster pass proves that none of its
// loops was cut short. llvmpipe (lavapipe) silently ends every loop of an
// invocation once 65535 iterations have run in total, counted per SIMD
// vector across all its loops, and execution goes on after the cut loop, so
// a counter at the end of main() alone would count truncated work too. The
// limiter only ever counts down: once it has run out, every later loop ends
// after its first pass. So the last thing an invocation does is a sentinel
// loop that must run `sentinel_passes` (2) passes; it reaches its natural
// end only if no loop before it was cut, and only then is the item counted.
// The host compares the count with the number of work items (Completion in
// src/raster/completion.rs) and fails the render when it falls short.
//
// The includer defines COMPLETION_BINDING (a binding after its own) and
// COMPLETION_SLOT (which counter its pass adds to).

layout(std430, set = 0, binding = COMPLETION_BINDING) buffer Completion {
    uint sentinel_passes; // written by the host: 2 (more only to test this)
    uint finished[];      // per pass: work items that completed
} completion;

#ifdef COMPLETION_SUBGROUP
// An includer that defines COMPLETION_SUBGROUP counts once per subgroup
// (subgroupAdd, then one atomic from one lane) instead of once per
// invocation: llvmpipe runs a buffer atomic lane by lane, and every pass
// adds to the same word.
#extension GL_KHR_shader_subgroup_basic : require
#extension GL_KHR_shader_subgroup_arithmetic : require
#endif

// Counts this invocation's work item as finished if no loop was cut.
void record_completion() {
    uint passes = completion.sentinel_passes;
    uint k = 0u;
    for (; k < passes; k++) {
    }
#ifdef COMPLETION_SUBGROUP
    uint finished = subgroupAdd(k == passes ? 1u : 0u);
    if (subgroupElect() && finished > 0u) {
        atomicAdd(completion.finished[COMPLETION_SLOT], finished);
    }
#else
    if (k == passes) {
        atomicAdd(completion.finished[COMPLETION_SLOT], 1u);
    }
#endif
}
