#version 430
// Generic exclusive prefix scan, level 3 of 3: each block scans its values again and adds the
// scanned sum of the blocks before it.
#include "common.glsl"
layout(local_size_x = WG) in;
#include "block_scan.glsl"

#define ITEMS 4u
#define BLOCK (WG * ITEMS)

layout(std430, binding = 0) readonly buffer Values { uvec2 values[]; };
layout(std430, binding = 1) readonly buffer BlockSums { uvec2 block_sums[]; };
layout(std430, binding = 3) writeonly buffer Scanned { uvec2 scanned[]; };

uniform uint n;

void main() {
    uint first = gl_WorkGroupID.x * BLOCK + gl_LocalInvocationID.x * ITEMS;
    uvec2 own[ITEMS];
    uvec2 sum = uvec2(0u);
    for (uint k = 0u; k < ITEMS; k++) {
        own[k] = first + k < n ? values[first + k] : uvec2(0u);
        sum += own[k];
    }
    uvec2 total;
    uvec2 running = block_exclusive_scan(sum, total) + block_sums[gl_WorkGroupID.x];
    for (uint k = 0u; k < ITEMS; k++) {
        if (first + k < n) scanned[first + k] = running;
        running += own[k];
    }
}
