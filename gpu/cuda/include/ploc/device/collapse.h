// Subtree collapsing (docs/design.md §1, step 5), mirrored from reference/spec/collapse.py, as data-parallel passes.
//
// The binary tree's interior nodes come in batches, one per PLOC iteration: iteration t created
// the contiguous id range [b(t+1), b(t)), and its children are leaves or come from earlier
// batches (larger ids). So a bottom-up pass is one parallel loop per batch from the first to the
// last, and a top-down pass the same loops in reverse; no node waits on another of its batch.
//
//   costs (bottom-up)  cost_leaf = (c_I·SA)·n, cost_interior = ((c_T·SA) + C(l)) + C(r),
//                      collapsible = n <= k (fixed) | cost_leaf < cost_interior (adaptive)
//   states (top-down)  a child of an interior node is a leaf if collapsible, else interior;
//                      everything below a leaf is invalid; the root is never a leaf (N > 1)
//   compaction         one exclusive scan over (valid << 32 | leaf size) gives each kept node its
//                      new id and each leaf its first primitive, in node order (scan.h)
//   primitives         each leaf writes its primitives, left to right, from its first
//
// What the passes keep is what a later pass reads, and no more:
// - One byte per node holds the decision, written bottom-up, then the state, written top-down in
//   its place: a node's parent reads the decision just before it writes the state, and no one
//   reads the byte between.
// - The fixed leaf size decides by n alone, so without a trace it computes no costs.
// - A leaf places its own primitives by a walk of its subtree (CollapsedTree::leaf), so no pass
//   carries each node's leaf and offset down the tree.
// - A primitive's leaf is collapsible and has one primitive: the leaf pass writes these, so the
//   bottom-up pass reads every child alike.
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <vector>

#include <thrust/for_each.h>
#include <thrust/iterator/counting_iterator.h>

#include "../bvh.h"
#include "../config.h"
#include "../geometry.h"
#include "context.h"
#include "merge.h"
#include "scan.h"
#if !PLOC_CUDA
#include "../native/prefetch.h"
#endif

PLOC_DETAIL_BEGIN

constexpr uint8_t kInvalid = 0, kInterior = 1, kLeaf = 2;  // trace.STATE_*

// A node's primitive count and SAH cost, side by side: the bottom-up pass reads both of each child.
struct Subtree {
  int32_t size;
  float cost;  // when costs are computed
};

struct CollapseArrays {
  const float* lo;
  const float* hi;
  const int32_t* left;
  const int32_t* right;
  float s, c_t, c_i;
  int32_t max_leaf;    // 0: adaptive
  int32_t first_leaf;  // N - 1: ids from here on are the primitives' leaves
  bool costs;          // the SAH costs too (the adaptive leaf size, or a trace); else the sizes alone
  Subtree* subtree;
  uint8_t* state;      // collapsible (0 / 1) bottom-up, then the state top-down
  // recorded only in debug mode (null otherwise)
  uint8_t* collapsible;
  float* area;
  float* cost_leaf;
  float* cost_interior;

  PLOC_HD bool is_leaf(int32_t v) const { return v >= first_leaf; }
};

PLOC_HD float frame_area(const CollapseArrays& a, int32_t v) {
  const float s = a.s;
  const int64_t b = row3(v);
  return surface_area(a.lo[b] * s, a.lo[b + 1] * s, a.lo[b + 2] * s, a.hi[b] * s, a.hi[b + 1] * s, a.hi[b + 2] * s);
}

// The two passes over the batches read their nodes in order but each child's entry (the
// bottom-up pass its Subtree, the top-down pass its state byte) by gather, which the CPU's
// prefetchers do not follow: native, each node asks early for the children's entries of the node
// kAhead on, so the gathers overlap (prefetch.h: a prefetch the compiler keeps). Measured on the
// lab machine at 10M primitives, two threads, best of 8 builds in one process: the bottom-up pass
// 81 -> 53 ms, the top-down pass 26 -> 23 ms; kAhead 24 to 48 alike, 12 about 25 % slower in the
// bottom-up pass. CUDA: nothing.
constexpr int32_t kAhead = 32;
template <class Entry>
PLOC_HD void prefetch_children(const CollapseArrays& a, const Entry* entries, int32_t v) {
#if !PLOC_CUDA
  if (v + kAhead < a.first_leaf) {
    prefetch(entries + a.left[v + kAhead]);
    prefetch(entries + a.right[v + kAhead]);
  }
#else
  (void)a, (void)entries, (void)v;
#endif
}

// The SAH cost of a leaf of n primitives whose box has `area`: c_i · A · n, in this order.
PLOC_HD float leaf_cost(float c_i, float area, int32_t n) { return (c_i * area) * static_cast<float>(n); }

// A primitive's leaf: always collapsible, cost_interior = inf.
struct LeafCosts {
  CollapseArrays a;
  PLOC_HD void operator()(int64_t k) const {
    const int32_t v = a.first_leaf + static_cast<int32_t>(k);
    a.subtree[v].size = 1;
    a.state[v] = 1;
    if (!a.costs) return;
    const float area = frame_area(a, v);
    const float leaf = leaf_cost(a.c_i, area, 1);
    a.subtree[v].cost = leaf;
    if (a.area) {
      a.collapsible[v] = 1;
      a.area[v] = area;
      a.cost_leaf[v] = leaf;
      a.cost_interior[v] = INFINITY;
    }
  }
};

#if !PLOC_CUDA
// LeafCosts for a chunk of primitives, native and without a trace: a plain loop over the arrays
// themselves (restrict: the bytes of `state` alias nothing the loop reads), which the compiler
// vectorises; one index at a time the pass is bound by its arithmetic, not its bytes (measured,
// interleaved runs: the collapse 1.10x faster at 806k primitives, 1.02x and 1.09x at 10M). Each
// lane does LeafCosts's operations in its order (no contraction: -ffp-contract=off), so every
// cost is bit-identical.
struct LeafCostsChunk {
  static constexpr int64_t kChunk = 4096;
  CollapseArrays a;
  int64_t n;
  void operator()(int64_t chunk) const {
    const int64_t begin = chunk * kChunk, end = std::min(n, begin + kChunk);
    const float* __restrict lo = a.lo + row3(a.first_leaf);
    const float* __restrict hi = a.hi + row3(a.first_leaf);
    Subtree* __restrict subtree = a.subtree + a.first_leaf;
    uint8_t* __restrict state = a.state + a.first_leaf;
    const float s = a.s, c_i = a.c_i;
    for (int64_t k = begin; k < end; ++k) {
      const float area = surface_area(lo[3 * k] * s, lo[3 * k + 1] * s, lo[3 * k + 2] * s, hi[3 * k] * s,
                                      hi[3 * k + 1] * s, hi[3 * k + 2] * s);
      subtree[k].size = 1;
      subtree[k].cost = leaf_cost(c_i, area, 1);
      state[k] = 1;
    }
  }
};
#endif

// kCosts: CollapseArrays::costs, as a template argument for the inner loop.
template <bool kCosts>
struct InteriorCosts {
  CollapseArrays a;
  PLOC_HD void operator()(int64_t index) const {
    const int32_t v = static_cast<int32_t>(index);
    prefetch_children(a, a.subtree, v);
    const int32_t l = a.left[v], r = a.right[v];
    const Subtree sl = a.subtree[l], sr = a.subtree[r];
    const int32_t n = sl.size + sr.size;
    a.subtree[v].size = n;
    if (!kCosts) {
      a.state[v] = n <= a.max_leaf;
      return;
    }
    const float area = frame_area(a, v);
    const float leaf = leaf_cost(a.c_i, area, n);
    const float interior = ((a.c_t * area) + sl.cost) + sr.cost;
    const bool collapsible = a.max_leaf > 0 ? n <= a.max_leaf : leaf < interior;
    a.subtree[v].cost = collapsible ? leaf : interior;
    a.state[v] = collapsible;
    if (a.area) {
      a.collapsible[v] = collapsible;
      a.area[v] = area;
      a.cost_leaf[v] = leaf;
      a.cost_interior[v] = interior;
    }
  }
};

struct RootState {
  CollapseArrays a;
  int32_t node_count;
  PLOC_HD void operator()(int64_t) const { a.state[0] = node_count == 1 ? kLeaf : kInterior; }
};

// Node v's state is final (its parent's batch ran); its children's bytes still hold their decisions.
struct ChildStates {
  CollapseArrays a;
  PLOC_HD void operator()(int64_t index) const {
    const int32_t v = static_cast<int32_t>(index);
    prefetch_children(a, a.state, v);
    const uint8_t st = a.state[v];
    const int32_t children[2] = {a.left[v], a.right[v]};
    for (int k = 0; k < 2; ++k) {
      const int32_t c = children[k];
      a.state[c] = st == kInterior ? (a.state[c] ? kLeaf : kInterior) : kInvalid;
    }
  }
};

// The output arrays and the rows of one kept node.
struct CollapsedTree {
  CollapseArrays a;
  const int32_t* order;
  float* lo;
  float* hi;
  int32_t *left, *right, *first, *count, *prims;

  PLOC_HD void copy_box(int32_t u, int32_t v) const {
    for (int k = 0; k < 3; ++k) {
      lo[row3(u) + k] = a.lo[row3(v) + k];
      hi[row3(u) + k] = a.hi[row3(v) + k];
    }
  }
  PLOC_HD void interior(int32_t u, int32_t v, int32_t new_left, int32_t new_right) const {
    copy_box(u, v);
    left[u] = new_left;
    right[u] = new_right;
    first[u] = -1;
    count[u] = 0;
  }
  // The leaf's row, and its primitives from prims[start] in the binary tree's left-to-right order.
  PLOC_HD void leaf(int32_t u, int32_t v, int32_t start) const {
    copy_box(u, v);
    left[u] = -1;
    right[u] = -1;
    first[u] = start;
    count[u] = a.subtree[v].size;
    if (!place_left_first(v, prims + start)) place_smaller_first(v, prims + start);
  }
  static constexpr int kStack = 32;
  // Down the left child, the right one stacked, each primitive at the next place: no sizes read.
  // False, with some primitives placed, where the subtree is too deep for the stack.
  PLOC_HD bool place_left_first(int32_t v, int32_t* out) const {
    int32_t stack[kStack];
    int depth = 0;
    for (int32_t w = v;;) {
      if (a.is_leaf(w)) {
        *out++ = order[w - a.first_leaf];
        if (depth == 0) return true;
        w = stack[--depth];
      } else {
        if (depth == kStack) return false;
        stack[depth++] = a.right[w];
        w = a.left[w];
      }
    }
  }
  // Down the smaller child, the larger one stacked with its offset: the stack holds at most
  // log2(size) <= 30 entries, since the walk is inside each stacked node's sibling, which has at
  // most half its parent's primitives.
  PLOC_HD void place_smaller_first(int32_t v, int32_t* out) const {
    int32_t stack_node[kStack], stack_offset[kStack];
    int depth = 0;
    int32_t w = v, offset = 0;
    for (;;) {
      if (a.is_leaf(w)) {
        out[offset] = order[w - a.first_leaf];
        if (depth == 0) return;
        --depth;
        w = stack_node[depth];
        offset = stack_offset[depth];
        continue;
      }
      const int32_t l = a.left[w], r = a.right[w];
      const int32_t nl = a.subtree[l].size, nr = a.subtree[r].size;
      const bool left_smaller = nl <= nr;
      stack_node[depth] = left_smaller ? r : l;
      stack_offset[depth] = left_smaller ? offset + nl : offset;
      ++depth;
      w = left_smaller ? l : r;
      offset = left_smaller ? offset : offset + nl;
    }
  }
};

// The trace's arrays of sizes and costs.
struct SplitSubtrees {
  const Subtree* subtree;
  int32_t* size;
  float* cost;
  PLOC_HD void operator()(int64_t v) const {
    size[v] = subtree[v].size;
    cost[v] = subtree[v].cost;
  }
};

template <class F>
void parallel_range(Context& ctx, const char* what, int32_t begin, int32_t end, F f) {
  for_each_index(ctx, what, begin, end, f);
}

#if PLOC_CUDA
struct KeptAndLeafSize {
  CollapseArrays a;
  PLOC_HD uint64_t operator()(int64_t index) const {
    const int32_t v = static_cast<int32_t>(index);
    const uint64_t valid = a.state[v] != kInvalid;
    return (valid << 32) | (a.state[v] == kLeaf ? static_cast<uint64_t>(a.subtree[v].size) : 0u);
  }
};

struct WriteCollapsed {
  CollapsedTree tree;
  const uint64_t* scan;
  int32_t* new_id;  // trace only
  PLOC_HD int32_t id(int32_t v) const { return static_cast<int32_t>(scan[v] >> 32); }
  PLOC_HD void operator()(int64_t index) const {
    const int32_t v = static_cast<int32_t>(index);
    const uint8_t st = tree.a.state[v];
    if (new_id) new_id[v] = st == kInvalid ? -1 : id(v);
    if (st == kInterior) tree.interior(id(v), v, id(tree.a.left[v]), id(tree.a.right[v]));
    if (st == kLeaf) tree.leaf(id(v), v, static_cast<int32_t>(scan[v] & kKeptMask));
  }
};

// The kept nodes' rows; returns their count. `alloc(kept)` allocates the output arrays into `tree`.
template <class Allocate>
int32_t compact(Context& ctx, int32_t m, CollapsedTree& tree, Allocate alloc, int32_t* new_id) {
  DeviceArray<uint64_t> scan(m + 1, ctx, "collapse: compaction scan");
  const uint64_t total = exclusive_scan(ctx, "collapse: compaction scan", KeptAndLeafSize{tree.a}, m, scan.data());
  const int32_t kept = static_cast<int32_t>(total >> 32);
  alloc(kept);
  parallel_range(ctx, "collapse: compaction", 0, m, WriteCollapsed{tree, scan.data(), new_id});
  return kept;
}
#else
// Block b's kept and leaf bits from its 64 state bytes, 8 at a time: a state byte is 0, 1 or 2,
// so bit 0 of (x | x >> 1) is "kept" and bit 1 of x is "leaf", and one multiply gathers bit 0
// of each of the 8 bytes into the top byte (byte k to bit 56 + k).
struct StateBlock {
  CollapseArrays a;
  int32_t m;
  uint64_t* leaf_words;
  static uint64_t gather8(uint64_t x) { return ((x & 0x0101010101010101ull) * 0x0102040810204080ull) >> 56; }
  BlockBits operator()(int64_t b) const {
    uint64_t kept = 0, leaves = 0;
    const int64_t first = 64 * b;
    if (first + 64 <= m) {
      for (int k = 0; k < 8; ++k) {
        uint64_t x;
        std::memcpy(&x, a.state + first + 8 * k, 8);
        kept |= gather8(x | x >> 1) << (8 * k);
        leaves |= gather8(x >> 1) << (8 * k);
      }
    } else {
      for (int64_t v = first; v < m; ++v) {
        kept |= uint64_t(a.state[v] != kInvalid) << (v - first);
        leaves |= uint64_t(a.state[v] == kLeaf) << (v - first);
      }
    }
    uint64_t sum = 0;
    for (uint64_t w = leaves; w; w &= w - 1) sum += static_cast<uint64_t>(a.subtree[first + lowest_bit(w)].size);
    leaf_words[b] = leaves;
    return {kept, sum};
  }
};

// One tile of kScanTile nodes, from the tile's offsets, in node order; the kept nodes found by
// their bits, a node's new id the kept bits below it, its children's new ids by rank.
struct WriteCollapsedTile {
  CollapsedTree tree;
  const BitRanks* ranks;
  const uint64_t* leaf_words;
  void operator()(int64_t t) const {
    const CollapseArrays& a = tree.a;
    const uint64_t offset = ranks->tile_offset(t);
    int32_t u = static_cast<int32_t>(offset >> 32), start = static_cast<int32_t>(offset & kKeptMask);
    for (int64_t b = t * kBlocksPerTile; b < (t + 1) * kBlocksPerTile; ++b) {
      const uint64_t kept = ranks->word(b), leaves = leaf_words[b];
      const auto id = [&](int bit) { return u + popcount64(kept & ((uint64_t(1) << bit) - 1)); };
      for (uint64_t w = kept & ~leaves; w; w &= w - 1) {
        const int bit = lowest_bit(w);
        const int32_t v = static_cast<int32_t>(64 * b + bit);
        tree.interior(id(bit), v, ranks->rank(a.left[v]), ranks->rank(a.right[v]));
      }
      for (uint64_t w = leaves; w; w &= w - 1) {
        const int bit = lowest_bit(w);
        const int32_t v = static_cast<int32_t>(64 * b + bit);
        tree.leaf(id(bit), v, start);
        start += a.subtree[v].size;
      }
      u += popcount64(kept);
    }
  }
};

struct NewIds {
  const uint8_t* state;
  const BitRanks* ranks;
  int32_t* new_id;
  void operator()(int64_t v) const { new_id[v] = state[v] == kInvalid ? -1 : ranks->rank(v); }
};

template <class Allocate>
int32_t compact(Context& ctx, int32_t m, CollapsedTree& tree, Allocate alloc, int32_t* new_id) {
  const int64_t tiles = (m + kScanTile - 1) / kScanTile;
  DeviceArray<uint64_t> leaf_words(tiles * kBlocksPerTile, ctx, "collapse: leaf bits");
  const BitRanks ranks(ctx, "collapse: compaction scan", m, StateBlock{tree.a, m, leaf_words.data()});
  const int32_t kept = static_cast<int32_t>(ranks.total() >> 32);
  alloc(kept);
  for_each_index(ctx, "collapse: compaction", 0, ranks.tiles(), WriteCollapsedTile{tree, &ranks, leaf_words.data()},
                 1, m);
  if (new_id) for_each_index(ctx, "trace: new ids", 0, m, NewIds{tree.a.state, &ranks, new_id});
  return kept;
}
#endif

// The primitives' leaves: native and without a trace in vectorised chunks, else one per index.
inline void leaf_costs(Context& ctx, const CollapseArrays& a, int32_t n) {
#if !PLOC_CUDA
  if (a.costs && !a.area) {
    const int64_t chunks = (n + LeafCostsChunk::kChunk - 1) / LeafCostsChunk::kChunk;
    for_each_index(ctx, "collapse: leaf costs", 0, chunks, LeafCostsChunk{a, n}, 1, n);
    return;
  }
#endif
  parallel_range(ctx, "collapse: leaf costs", 0, n, LeafCosts{a});
}

// Collapses the binary tree (device arrays) into `out`; `batch_begin` has one entry per
// iteration plus one: b(0) = N - 1, ..., b(K) = 0. Records collapse/* into `trace` when given;
// with `out` null the tree stays on the device and is dropped (the benchmark).
inline void collapse(Context& ctx, int32_t n, const NodeArrays& nodes, const int32_t* order, float s,
                     const Config& config, const std::vector<int32_t>& batch_begin, Bvh* out, Trace* trace) {
  const int32_t m = 2 * n - 1;
  const bool adaptive = config.leaves == Config::kAdaptive;
  const bool costs = adaptive || trace;
  DeviceArray<Subtree> subtree(m, ctx, "collapse: subtree sizes and costs");
  DeviceArray<uint8_t> state(m, ctx, "collapse: decisions, then states");
  DeviceArray<uint8_t> collapsible;
  DeviceArray<float> area, cost_leaf, cost_interior;
  if (trace) {
    collapsible = DeviceArray<uint8_t>(m, ctx, "trace: decisions");
    area = DeviceArray<float>(m, ctx, "trace: areas");
    cost_leaf = DeviceArray<float>(m, ctx, "trace: leaf costs");
    cost_interior = DeviceArray<float>(m, ctx, "trace: interior costs");
  }
  const CollapseArrays a{nodes.lo, nodes.hi, nodes.left, nodes.right, s, config.c_t, config.c_i,
                         adaptive ? 0 : config.leaves, n - 1, costs, subtree.data(), state.data(),
                         collapsible.data(), area.data(), cost_leaf.data(), cost_interior.data()};

  leaf_costs(ctx, a, n);
  const int32_t batches = static_cast<int32_t>(batch_begin.size()) - 1;
  for (int32_t t = 0; t < batches; ++t) {
    if (costs) parallel_range(ctx, "collapse: interior costs", batch_begin[t + 1], batch_begin[t], InteriorCosts<true>{a});
    else parallel_range(ctx, "collapse: interior sizes", batch_begin[t + 1], batch_begin[t], InteriorCosts<false>{a});
  }
  parallel_range(ctx, "collapse: root state", 0, 1, RootState{a, m});
  for (int32_t t = batches - 1; t >= 0; --t)
    parallel_range(ctx, "collapse: child states", batch_begin[t + 1], batch_begin[t], ChildStates{a});

  DeviceArray<float> lo, hi;
  DeviceArray<int32_t> left, right, first, count, prims(n, ctx, "BVH primitives");
  DeviceArray<int32_t> new_id;
  if (trace) new_id = DeviceArray<int32_t>(m, ctx, "trace: new ids");
  CollapsedTree tree{a, order, nullptr, nullptr, nullptr, nullptr, nullptr, nullptr, prims.data()};
  const auto alloc = [&](int32_t kept) {
    lo = DeviceArray<float>(3 * static_cast<size_t>(kept), ctx, "BVH boxes");
    hi = DeviceArray<float>(3 * static_cast<size_t>(kept), ctx, "BVH boxes");
    left = DeviceArray<int32_t>(kept, ctx, "BVH children");
    right = DeviceArray<int32_t>(kept, ctx, "BVH children");
    first = DeviceArray<int32_t>(kept, ctx, "BVH leaf ranges");
    count = DeviceArray<int32_t>(kept, ctx, "BVH leaf ranges");
    tree.lo = lo.data();
    tree.hi = hi.data();
    tree.left = left.data();
    tree.right = right.data();
    tree.first = first.data();
    tree.count = count.data();
  };
  compact(ctx, m, tree, alloc, new_id.data());

  if (out) {
    out->lo = lo.to_host();
    out->hi = hi.to_host();
    out->left = left.to_host();
    out->right = right.to_host();
    out->first = first.to_host();
    out->count = count.to_host();
    out->prims = prims.to_host();
  }
  if (trace) {
    DeviceArray<int32_t> size(m, ctx, "trace: subtree sizes");
    DeviceArray<float> cost(m, ctx, "trace: costs");
    parallel_range(ctx, "trace: sizes and costs", 0, m, SplitSubtrees{subtree.data(), size.data(), cost.data()});
    trace->primitives = size.to_host();
    trace->area = area.to_host();
    trace->cost_leaf = cost_leaf.to_host();
    trace->cost_interior = cost_interior.to_host();
    trace->cost = cost.to_host();
    trace->collapsible = collapsible.to_host();
    trace->state = state.to_host();
    trace->new_id = new_id.to_host();
  }
}

PLOC_DETAIL_END
