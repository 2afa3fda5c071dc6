#version 430
// Step 4b, mutual merges, scan level 2 (one workgroup): scans the per-workgroup counts, then
// books the iteration on the GPU so that no read back is needed:
//   m merges take the interior ids next_free-m .. next_free-1 (sequential.py), recorded as this
//   iteration's batch for the collapse (its first id, its size and its dispatch arguments);
//   the survivors are the next cluster count, and the next iteration's indirect dispatch
//   arguments are ceil(count / WG) workgroups, or 0 once one cluster is left (the host may then
//   issue further iterations: they do nothing).
#include "common.glsl"
layout(local_size_x = WG) in;
#include "block_scan.glsl"

layout(std430, binding = 0) buffer State { uint state[]; };
layout(std430, binding = 4) buffer BlockSums { uvec2 block_sums[]; };
layout(std430, binding = 5) writeonly buffer BatchArgs { uint batch_args[]; };    // 3 per batch
layout(std430, binding = 6) writeonly buffer BatchRange { uint batch_range[]; };  // first, size

uniform uint parity;

void main() {
    uint t = gl_LocalInvocationID.x;
    uint c = state[S_COUNT + parity];
    uint next = 1u - parity;
    if (c <= 1u) {  // finished: carry the state over unchanged
        if (t == 0u) {
            state[S_COUNT + next] = c;
            state[S_NEXT_FREE + next] = state[S_NEXT_FREE + parity];
            state[S_ARGS + 3u * next] = 0u;
        }
        return;
    }
    uint blocks = (c + WG - 1u) / WG;
    uvec2 carry = uvec2(0u);
    for (uint base = 0u; base < blocks; base += WG) {
        uvec2 v = base + t < blocks ? block_sums[base + t] : uvec2(0u);
        uvec2 total;
        uvec2 before = block_exclusive_scan(v, total);
        if (base + t < blocks) block_sums[base + t] = carry + before;
        carry += total;
    }
    if (t == 0u) {
        uint merges = carry.x, survivors = carry.y;
        uint first_id = state[S_NEXT_FREE + parity] - merges;
        uint k = state[S_ITERATIONS];
        batch_range[2u * k] = first_id;
        batch_range[2u * k + 1u] = merges;
        batch_args[3u * k] = (merges + WG - 1u) / WG;
        batch_args[3u * k + 1u] = 1u;
        batch_args[3u * k + 2u] = 1u;
        state[S_ITERATIONS] = k + 1u;
        state[S_NEXT_FREE + next] = first_id;
        state[S_COUNT + next] = survivors;
        state[S_ARGS + 3u * next] = survivors > 1u ? (survivors + WG - 1u) / WG : 0u;
        state[S_ARGS + 3u * next + 1u] = 1u;
        state[S_ARGS + 3u * next + 2u] = 1u;
    }
}
