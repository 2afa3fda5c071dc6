#version 430
// Step 3a, sort: one pass of the stable LSD radix sort of (code, primitive index) counts the
// 8-bit digit of each key in a tile of TILE keys. The counts go digit-major, tile-minor,
// hist[digit * tiles + tile], so one exclusive scan of hist gives every (digit, tile) the first
// output position of its keys, and equal digits keep the order of their tiles.
#include "common.glsl"
layout(local_size_x = WG) in;

#define DIGITS 256u
#define ITEMS 4u
#define TILE (WG * ITEMS)

layout(std430, binding = 0) readonly buffer Keys { uint keys[]; };  // the word being sorted on
layout(std430, binding = 1) writeonly buffer Hist { uvec2 hist[]; };

uniform uint n;
uniform uint shift;
uniform uint tiles;
shared uint counts[DIGITS];

void main() {
    uint t = gl_LocalInvocationID.x;
    uint tile = gl_WorkGroupID.x;
    counts[t] = 0u;  // WG == DIGITS
    barrier();
    for (uint r = 0u; r < ITEMS; r++) {
        uint e = tile * TILE + r * WG + t;
        if (e < n) atomicAdd(counts[(keys[e] >> shift) & 0xFFu], 1u);
    }
    barrier();
    hist[t * tiles + tile] = uvec2(counts[t], 0u);
}
