#version 430
// Step 4b, mutual merges, scan level 1: per workgroup of WG slots, how many merge and how many
// clusters survive. New node ids and next positions then come from exclusive prefix scans over
// these flags in slot order (never from atomic counters), so they are deterministic.
#include "common.glsl"
layout(local_size_x = WG) in;
#include "block_scan.glsl"

layout(std430, binding = 0) buffer State { uint state[]; };
layout(std430, binding = 2) readonly buffer Nearest { int nn[]; };
layout(std430, binding = 4) writeonly buffer BlockSums { uvec2 block_sums[]; };

uniform uint parity;
#include "mutual_merges.glsl"

void main() {
    int c = int(state[S_COUNT + parity]);
    uvec2 total;
    block_exclusive_scan(merge_flags(int(gl_GlobalInvocationID.x), c), total);
    if (gl_LocalInvocationID.x == 0u) block_sums[gl_WorkGroupID.x] = total;
}
