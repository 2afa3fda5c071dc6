#version 430
// Step 3b, sort: one pass of the stable LSD radix sort moves each (code hi, code lo, index) to
// its place. A key's place is the scanned start of its (digit, tile) plus its rank among the
// keys of the same digit that come before it in the tile. The tile is read in ITEMS rounds of WG
// keys; within a round each digit gets a WG-bit mask of the invocations holding it (atomicOr is
// order-independent) and the rank is the population count of the lower bits: stable, with no
// subgroup operations and one shared-memory table of 8 KB.
#include "common.glsl"
layout(local_size_x = WG) in;

#define DIGITS 256u
#define ITEMS 4u
#define TILE (WG * ITEMS)
#define MASK_WORDS (WG / 32u)

layout(std430, binding = 0) readonly buffer KeysLoIn { uint keys_lo_in[]; };
layout(std430, binding = 1) readonly buffer KeysHiIn { uint keys_hi_in[]; };
layout(std430, binding = 2) readonly buffer ValuesIn { uint values_in[]; };
layout(std430, binding = 3) writeonly buffer KeysLoOut { uint keys_lo_out[]; };
layout(std430, binding = 4) writeonly buffer KeysHiOut { uint keys_hi_out[]; };
layout(std430, binding = 5) writeonly buffer ValuesOut { uint values_out[]; };
layout(std430, binding = 6) readonly buffer Offsets { uvec2 offsets[]; };  // scanned hist

uniform uint n;
uniform uint shift;
uniform uint tiles;
uniform uint high_word;  // 1: the digit comes from the high word of the code

shared uint masks[DIGITS * MASK_WORDS];
shared uint next_place[DIGITS];

void main() {
    uint t = gl_LocalInvocationID.x;
    uint tile = gl_WorkGroupID.x;
    next_place[t] = offsets[t * tiles + tile].x;  // WG == DIGITS
    uint word = t / 32u, below = (1u << (t % 32u)) - 1u;
    for (uint r = 0u; r < ITEMS; r++) {
        for (uint w = 0u; w < MASK_WORDS; w++) masks[t * MASK_WORDS + w] = 0u;
        barrier();
        uint e = tile * TILE + r * WG + t;
        bool valid = e < n;
        uint lo = 0u, hi = 0u, digit = 0u;
        if (valid) {
            lo = keys_lo_in[e];
            #ifdef HIGH_WORDS
            hi = keys_hi_in[e];
            #endif
            digit = ((high_word != 0u ? hi : lo) >> shift) & 0xFFu;
            atomicOr(masks[digit * MASK_WORDS + word], 1u << (t % 32u));
        }
        barrier();
        if (valid) {
            uint rank = bitCount(masks[digit * MASK_WORDS + word] & below);
            for (uint w = 0u; w < word; w++) rank += uint(bitCount(masks[digit * MASK_WORDS + w]));
            uint place = next_place[digit] + rank;
            keys_lo_out[place] = lo;
            #ifdef HIGH_WORDS
            keys_hi_out[place] = hi;
            #endif
            values_out[place] = values_in[e];
        }
        barrier();
        uint round_count = 0u;
        for (uint w = 0u; w < MASK_WORDS; w++) round_count += uint(bitCount(masks[t * MASK_WORDS + w]));
        next_place[t] += round_count;
        barrier();
    }
}
