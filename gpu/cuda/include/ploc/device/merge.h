// Mutual merges and compaction (docs/design.md §1, step 4b-c), per cluster slot, for both backends.
//
// Slot i merges when nn(nn(i)) = i and i < nn(i); slot nn(i) is emptied. One exclusive scan over
// the packed flags (merging << 32 | kept) gives at once each merge's rank (new node id
// next_free - merges + rank, so the ids count down and the last merge is the root, node 0) and
// each kept slot's place in the next, shorter cluster array, order preserved:
//
//   slot         0   1   2   3   4   5          nn(i)   1   0   3   2   3   4
//   merging      1   0   1   0   0   0          kept    1   0   1   0   1   1
//   next slot    0   -   1   -   2   3          new id  n-2 -   n-1 -   -   -   (n = next_free)
//
// The scan runs in three phases over tiles of slots, as the GPU runs it over blocks: count each
// tile's flags, scan the tile counts, then each tile scans its own flags from its offset and
// writes. The CUDA backend runs the tiles as thread blocks (device/iterate_cuda.cuh), a thread per
// slot; the native backend as CPU tasks that take their slots a flag word of 64 at a time (below),
// both writing through the same merge_pair.
#pragma once

#include <cstdint>

#include "../block/window.h"
#include "../geometry.h"
#include "../system.h"

#if !PLOC_CUDA && defined(__AVX2__)
#include <immintrin.h>
#endif

PLOC_DETAIL_BEGIN

struct NodeArrays {
  float* lo;  // (M, 3) input coordinates
  float* hi;
  int32_t* left;
  int32_t* right;
};

// Where node v's row of an (M, 3) array starts: 3·v in 64 bits, since it passes 2^31 from about
// 358M primitives on while v itself stays an int32 (config.h: kMaxPrimitives).
PLOC_HD int64_t row3(int32_t v) { return 3 * static_cast<int64_t>(v); }

constexpr uint64_t kKeptMask = 0xFFFFFFFFull;

PLOC_HD uint64_t merge_flags(int32_t i, const int32_t* nn) {
  const int32_t j = nn[i];
  const bool mutual = nn[j] == i;
  const uint64_t merging = mutual && i < j;
  const uint64_t kept = !(mutual && i > j);
  return (merging << 32) | kept;
}

// Slot i's merge with slot nn(i) into the new node `node`, written at `position` of the next
// cluster array: the node's box is the union of the two clusters' boxes (each a node's box, in
// input coordinates) in the reference's operand order, union(box of slot i, box of slot nn(i)).
PLOC_HD void merge_pair(int32_t i, int32_t node, int32_t position, const int32_t* nn, const Cluster* cur,
                        Cluster* next, const NodeArrays& nodes) {
  const Cluster &a = cur[i], &b = cur[nn[i]];
  Cluster u;
  for (int k = 0; k < 3; ++k) {
    u.lo[k] = union_lo(a.lo[k], b.lo[k]);
    u.hi[k] = union_hi(a.hi[k], b.hi[k]);
    nodes.lo[row3(node) + k] = u.lo[k];
    nodes.hi[row3(node) + k] = u.hi[k];
  }
  u.id = node;
  u.unused = 0;
  nodes.left[node] = a.id;
  nodes.right[node] = b.id;
  next[position] = u;
}

// Writes slot i's part of the next cluster array and, for a merge, the new node. `prefix` is the
// exclusive scan of the flags at i; `merges` the iteration's total; `next_free` the first id the
// iteration's merges must stay below. Mirrors the merge and compaction loops of sequential.py.
PLOC_HD void mutual_merge_and_compaction(int32_t i, uint64_t prefix, uint64_t flags, int32_t merges,
                                         int32_t next_free, const int32_t* nn, const Cluster* cur, Cluster* next,
                                         const NodeArrays& nodes, int32_t* new_node_out, int32_t* next_position_out) {
  const bool merging = (flags >> 32) != 0;
  const bool kept = (flags & kKeptMask) != 0;
  const int32_t position = static_cast<int32_t>(prefix & kKeptMask);
  int32_t node = -1;
  if (merging) {
    node = next_free - merges + static_cast<int32_t>(prefix >> 32);
    merge_pair(i, node, position, nn, cur, next, nodes);
  } else if (kept) {
    next[position] = cur[i];
  }
  if (new_node_out) new_node_out[i] = node;
  if (next_position_out) next_position_out[i] = kept ? position : -1;
}

#if !PLOC_CUDA
// The native tiles take their slots 64 at a time, a flag word: the flags of the word's slots as
// two bitmasks (bit b for slot w + b), so that the writes are loops over set bits. Whether a slot
// merges, stays or goes then costs no branch of its own: taken per slot, as the loop above does,
// that branch is mispredicted about every other slot, and each miss stalls the loads behind it.
//
//   slot w + b     0   1   2   3   4   5
//   merging        1   0   1   0   0   0      merging: bits 0, 2   new ids node, node + 1
//   kept           1   0   1   0   1   1      kept:    bits 0, 2, 4, 5   positions p .. p + 3
//
// A merge's new id is the word's first plus the merges before it in the word, a kept slot's next
// position the word's first plus the popcount of the kept bits below it: the exclusive scan of
// merge_flags, taken a word at a time.
constexpr int32_t kWordSlots = 64;

struct FlagWord {
  uint64_t merging = 0, kept = 0;
};

// merge_flags of the slots [w, w + n), n <= kWordSlots. The AVX2 path takes 8 slots a step with
// one gather of nn(nn(i)); its comparisons are merge_flags' integer comparisons lane by lane, so
// the words are the same bits.
inline FlagWord flag_word(int32_t w, int32_t n, const int32_t* nn) {
  FlagWord f;
#if defined(__AVX2__)
  if (n == kWordSlots) {
    const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
    for (int32_t b = 0; b < kWordSlots; b += 8) {
      const __m256i i = _mm256_add_epi32(_mm256_set1_epi32(w + b), lane);
      const __m256i j = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(nn + w + b));
      const __m256i mutual = _mm256_cmpeq_epi32(_mm256_i32gather_epi32(nn, j, 4), i);
      const __m256i merging = _mm256_and_si256(mutual, _mm256_cmpgt_epi32(j, i));   // i < j
      const __m256i emptied = _mm256_and_si256(mutual, _mm256_cmpgt_epi32(i, j));   // i > j
      f.merging |= static_cast<uint64_t>(_mm256_movemask_ps(_mm256_castsi256_ps(merging))) << b;
      f.kept |= static_cast<uint64_t>(_mm256_movemask_ps(_mm256_castsi256_ps(emptied)) ^ 0xFF) << b;
    }
    return f;
  }
#endif
  for (int32_t b = 0; b < n; ++b) {
    const uint64_t flags = merge_flags(w + b, nn);
    f.merging |= (flags >> 32) << b;
    f.kept |= (flags & 1) << b;
  }
  return f;
}

// The set bits of a word: one instruction where the target has POPCNT, else the classic
// parallel bit count inline (libgcc's out-of-line one costs a call per merge).
inline int32_t bit_count(uint64_t bits) {
#if defined(__POPCNT__)
  return __builtin_popcountll(bits);
#else
  bits -= (bits >> 1) & 0x5555555555555555ull;
  bits = (bits & 0x3333333333333333ull) + ((bits >> 2) & 0x3333333333333333ull);
  bits = (bits + (bits >> 4)) & 0x0F0F0F0F0F0F0F0Full;
  return static_cast<int32_t>((bits * 0x0101010101010101ull) >> 56);
#endif
}

// mutual_merge_and_compaction for the n slots of the flag word at w, whose first merge takes id
// `node` and whose first kept slot goes to `position`.
inline void merge_word(int32_t w, int32_t n, const FlagWord& f, int32_t node, int32_t position, const int32_t* nn,
                       const Cluster* cur, Cluster* next, const NodeArrays& nodes, int32_t* new_node_out,
                       int32_t* next_position_out) {
  int32_t v = node;  // the merges in slot order take consecutive ids
  for (uint64_t bits = f.merging; bits; bits &= bits - 1) {
    const int b = __builtin_ctzll(bits);
    merge_pair(w + b, v++, position + bit_count(f.kept & ((uint64_t(1) << b) - 1)), nn, cur, next, nodes);
  }
  for (uint64_t bits = f.kept & ~f.merging; bits; bits &= bits - 1) {
    const int b = __builtin_ctzll(bits);
    next[position + bit_count(f.kept & ((uint64_t(1) << b) - 1))] = cur[w + b];
  }
  for (int32_t b = 0, v = node, p = position; b < n && (new_node_out || next_position_out); ++b) {
    const bool merging = (f.merging >> b) & 1, kept = (f.kept >> b) & 1;
    if (new_node_out) new_node_out[w + b] = merging ? v++ : -1;
    if (next_position_out) next_position_out[w + b] = kept ? p++ : -1;
  }
}
#endif

PLOC_DETAIL_END
