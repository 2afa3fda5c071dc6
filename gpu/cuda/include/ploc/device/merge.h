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
// writes. The native backend runs the tiles as CPU tasks; the CUDA backend as thread blocks
// (device/iterate_cuda.cuh), calling the same per-slot functions below.
#pragma once

#include <cstdint>

#include "../block/window.h"
#include "../geometry.h"
#include "../system.h"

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

// Writes slot i's part of the next cluster array and, for a merge, the new node: its box is the
// union of the two clusters' boxes (each a node's box, in input coordinates) in the reference's
// operand order, union(box of slot i, box of slot nn(i)). `prefix` is the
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
    const Cluster &a = cur[i], &b = cur[nn[i]];
    node = next_free - merges + static_cast<int32_t>(prefix >> 32);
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
  } else if (kept) {
    next[position] = cur[i];
  }
  if (new_node_out) new_node_out[i] = node;
  if (next_position_out) next_position_out[i] = kept ? position : -1;
}

PLOC_DETAIL_END
