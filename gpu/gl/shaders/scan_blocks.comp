#version 430
// Generic exclusive prefix scan, level 2 of 3: one workgroup scans the block sums in place,
// WG at a time with a running carry, and stores the grand total in the state buffer.
#include "common.glsl"
layout(local_size_x = WG) in;
#include "block_scan.glsl"

layout(std430, binding = 1) buffer BlockSums { uvec2 block_sums[]; };
layout(std430, binding = 2) buffer State { uint state[]; };

uniform uint blocks;

void main() {
    uint t = gl_LocalInvocationID.x;
    uvec2 carry = uvec2(0u);
    for (uint base = 0u; base < blocks; base += WG) {
        uvec2 v = base + t < blocks ? block_sums[base + t] : uvec2(0u);
        uvec2 total;
        uvec2 before = block_exclusive_scan(v, total);
        if (base + t < blocks) block_sums[base + t] = carry + before;
        carry += total;
    }
    if (t == 0u) {
        state[S_TOTAL] = carry.x;
        state[S_TOTAL + 1u] = carry.y;
    }
}
