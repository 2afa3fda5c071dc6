#version 430
// Generic exclusive prefix scan, level 1 of 3 (reduce, then scan, then propagate: no
// workgroup waits for another, as GL gives no forward-progress guarantee between workgroups):
// the sum of each block of BLOCK = WG * ITEMS uvec2 values.
#include "common.glsl"
layout(local_size_x = WG) in;
#include "block_scan.glsl"

#define ITEMS 4u
#define BLOCK (WG * ITEMS)

layout(std430, binding = 0) readonly buffer Values { uvec2 values[]; };
layout(std430, binding = 1) writeonly buffer BlockSums { uvec2 block_sums[]; };

uniform uint n;

void main() {
    uint first = gl_WorkGroupID.x * BLOCK + gl_LocalInvocationID.x * ITEMS;
    uvec2 sum = uvec2(0u);
    for (uint k = 0u; k < ITEMS; k++) if (first + k < n) sum += values[first + k];
    uvec2 total;
    block_exclusive_scan(sum, total);
    if (gl_LocalInvocationID.x == 0u) block_sums[gl_WorkGroupID.x] = total;
}
