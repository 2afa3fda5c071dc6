// Step 4, the PLOC iterations: nearest neighbours, mutual merges, compaction, until one cluster
// remains (Meister and Bittner 2018, Algorithm 1; sequential.build_sequential's loop).
//
// The leaf of the i-th sorted primitive is node N-1+i; the first cluster array (the end of the
// sort step, first_clusters) holds those leaves with their boxes (block/window.h: distances
// scale them into the normalised frame). Every iteration's
// merges take the ids just below the previous iteration's (merge.h), so iteration t creates the
// id range [b(t+1), b(t)) that the collapse later walks as one batch.
//
// Native: the host drives the loop and knows every count. CUDA: device/iterate_cuda.cuh keeps
// the count on the device and the host only looks every few iterations.
#pragma once

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <vector>

#include <thrust/for_each.h>
#include <thrust/iterator/counting_iterator.h>

#include "../api.h"
#include "../block/window.h"
#include "context.h"
#include "merge.h"
#include "nearest_neighbour.h"

PLOC_DETAIL_BEGIN

#if !PLOC_CUDA
// Leaves ahead whose box InitLeaves prefetches (native): at 16 the gather still waited on memory
// (64 measured 20-25% faster at 806k primitives, single thread).
constexpr int32_t kLeafPrefetch = 64;
#endif

// Leaves N-1+i and the first cluster array, from the sorted order.
struct InitLeaves {
  const float* boxes;
  const int32_t* order;
  int32_t n;
  NodeArrays nodes;
  Cluster* clusters;
  PLOC_HD void operator()(int64_t index) const {
    const int32_t i = static_cast<int32_t>(index), p = order[i], v = n - 1 + i;
#if !PLOC_CUDA
    // The boxes are gathered in sorted order, a random walk through the input: ask for the box
    // kLeafPrefetch leaves ahead now, so its cache miss overlaps the work of the leaves between.
    if (i + kLeafPrefetch < n) __builtin_prefetch(boxes + 6 * static_cast<int64_t>(order[i + kLeafPrefetch]));
#endif
    const float* b = boxes + 6 * static_cast<int64_t>(p);
    for (int k = 0; k < 3; ++k) {
      nodes.lo[row3(v) + k] = b[k];
      nodes.hi[row3(v) + k] = b[3 + k];
    }
    nodes.left[v] = -1;
    nodes.right[v] = -1;
    Cluster c;
    for (int k = 0; k < 3; ++k) {
      c.lo[k] = b[k];
      c.hi[k] = b[3 + k];
    }
    c.id = v;
    c.unused = 0;
    clusters[i] = c;
  }
};

// The end of the sort step: the leaves and the first cluster array, in sorted order.
inline void first_clusters(Context& ctx, int32_t n, const float* boxes, const int32_t* order, const NodeArrays& nodes,
                           Cluster* clusters) {
  for_each_index(ctx, "sort: leaves and the first clusters", 0, n, InitLeaves{boxes, order, n, nodes, clusters});
}

struct IterationsResult {
  int32_t iterations = 0;
  std::vector<int32_t> batch_begin;  // b(0) = N - 1, ..., b(K) = 0
};

#if !PLOC_CUDA
constexpr int32_t kMergeTile = 2048;
static_assert(kMergeTile % kWordSlots == 0, "a merge tile is whole flag words");

// The flag counts of tile t: (merges << 32) | kept, as merge_flags sums them.
struct CountTile {
  const int32_t* nn;
  int32_t count;
  uint64_t* sums;
  void operator()(int32_t t) const {
    uint64_t merges = 0, kept = 0;
    const int32_t end = std::min(count, (t + 1) * kMergeTile);
    for (int32_t w = t * kMergeTile; w < end; w += kWordSlots) {
      const FlagWord f = flag_word(w, std::min(kWordSlots, end - w), nn);
      merges += bit_count(f.merging);
      kept += bit_count(f.kept);
    }
    sums[t] = (merges << 32) | kept;
  }
};

struct MergeTile {
  const int32_t* nn;
  int32_t count, merges, next_free;
  const uint64_t* offsets;
  const Cluster* cur;
  Cluster* next;
  NodeArrays nodes;
  int32_t *new_node, *next_position;
  void operator()(int32_t t) const {
    int32_t node = next_free - merges + static_cast<int32_t>(offsets[t] >> 32);
    int32_t position = static_cast<int32_t>(offsets[t] & kKeptMask);
    const int32_t end = std::min(count, (t + 1) * kMergeTile);
    for (int32_t w = t * kMergeTile; w < end; w += kWordSlots) {
      const int32_t n = std::min(kWordSlots, end - w);
      const FlagWord f = flag_word(w, n, nn);
      merge_word(w, n, f, node, position, nn, cur, next, nodes, new_node, next_position);
      node += bit_count(f.merging);
      position += bit_count(f.kept);
    }
  }
};

// The iterations from the first cluster array in `cur` (`next` is the other side of the double
// buffer); `timings`, when given, receives the host time of the search and of the merge pass.
inline IterationsResult iterate(Context& ctx, int32_t n, float s, const Config& config, const Policy& policy,
                                const NodeArrays& nodes, Cluster* cur, Cluster* next, Trace* trace,
                                const Progress& progress, Timings* timings) {
  using Clock = std::chrono::steady_clock;
  const auto ms = [](Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double, std::milli>(b - a).count();
  };
  IterationsResult result;
  result.batch_begin.push_back(n - 1);
  DeviceArray<int32_t> nn(n, ctx, "nearest neighbours");
  std::vector<uint64_t> sums;
  int32_t count = n, next_free = n - 1;
  while (count > 1) {
    // Debug mode writes the iteration's arrays straight into the trace's storage.
    float* distance = nullptr;
    int32_t *new_node = nullptr, *next_position = nullptr, *neighbours = nn.data();
    if (trace) {
      const size_t at = trace->clusters.size();
      for (int32_t i = 0; i < count; ++i) trace->clusters.push_back(cur[i].id);
      trace->nn.resize(at + count);
      trace->distance.resize(at + count);
      trace->new_node.resize(at + count);
      trace->next_position.resize(at + count);
      distance = trace->distance.data() + at;
      new_node = trace->new_node.data() + at;
      next_position = trace->next_position.data() + at;
      neighbours = trace->nn.data() + at;
    }
    const auto t0 = Clock::now();
    nearest_neighbours(ctx, cur, s, count, config.radius_at(result.iterations), config.ties, policy, neighbours,
                       distance);
    const auto t1 = Clock::now();

    const int32_t tiles = (count + kMergeTile - 1) / kMergeTile;
    sums.resize(static_cast<size_t>(tiles));
    for_each_index(ctx, "mutual_merges: flag counts", 0, tiles, CountTile{neighbours, count, sums.data()}, 1, count);
    uint64_t total = 0;
    for (auto& v : sums) {
      const uint64_t x = v;
      v = total;
      total += x;
    }
    const int32_t merges = static_cast<int32_t>(total >> 32), kept = static_cast<int32_t>(total & kKeptMask);
    if (merges < 1) throw DeviceError("internal error: an iteration found no mutual pair");
    for_each_index(ctx, "mutual_merges+compaction", 0, tiles,
                   MergeTile{neighbours, count, merges, next_free, sums.data(), cur, next, nodes, new_node,
                             next_position},
                   1, count);
    if (timings) {
      const auto t2 = Clock::now();
      timings->nearest_neighbours += ms(t0, t1);
      timings->mutual_merges_compaction += ms(t1, t2);
    }
    if (trace) trace->offsets.push_back(static_cast<int64_t>(trace->clusters.size()));
    next_free -= merges;
    count = kept;
    std::swap(cur, next);
    result.batch_begin.push_back(next_free);
    ++result.iterations;
    if (progress) progress(count);
  }
  if (next_free != 0) throw DeviceError("internal error: node ids not used up");
  return result;
}
#endif

PLOC_DETAIL_END
