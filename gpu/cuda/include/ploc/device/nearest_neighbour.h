// The nearest-neighbour search pass (docs/design.md §1, step 4a): nn(i) and d(i, nn(i)) for every cluster.
//
// Both schedules rank candidates by the packed keys of block/window.h, so they agree bit for bit
// with each other and with the reference, whatever order they visit the pairs in:
// - window (default): the clusters are cut into tiles of B; a tile evaluates each pair (p, p + o)
//   of its window of B + 2r boxes once and offers it to both clusters (PLOC++'s trick). On the
//   CPU a tile is one task whose loops run offset-major so the compiler vectorises them over p
//   (native/window_avx512.h and native/window_avx2.h: the same tile vectorised by hand, chosen
//   at compile time where the CPU has the instructions); on the GPU a tile is a thread block
//   with the window in shared memory and atomicMin on the keys (block/window_search.cuh).
// - direct: each cluster evaluates its 2r candidates itself (twice the distance work, no state);
//   the GPU's fallback when the window does not fit in shared memory.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include <thrust/for_each.h>
#include <thrust/iterator/counting_iterator.h>

#include "../block/window.h"
#include "../config.h"
#include "context.h"
#include "../native/window_avx2.h"
#include "../native/window_avx512.h"

PLOC_DETAIL_BEGIN

#if !PLOC_CUDA
// d(p, p + o) for p in [p0, p1) over struct-of-arrays boxes: one vectorised loop (the restrict
// qualifiers tell the compiler the output does not alias the boxes).
inline void window_distances(float* __restrict out, const float* __restrict lx, const float* __restrict ly,
                             const float* __restrict lz, const float* __restrict hx, const float* __restrict hy,
                             const float* __restrict hz, int32_t p0, int32_t p1, int32_t o) {
  for (int32_t p = p0; p < p1; ++p)
    out[p] = union_area(lx[p], ly[p], lz[p], hx[p], hy[p], hz[p], lx[p + o], ly[p + o], lz[p + o], hx[p + o],
                        hy[p + o], hz[p + o]);
}

// One tile of the window schedule on one CPU thread: per offset o, the tile's distances
// d(p, p + o) in one vectorised loop, then each offered to p (forward) and to p + o (backward)
// as packed keys, each in one vectorised loop of 64-bit minima.
struct WindowTileSearch {
  const Cluster* clusters;
  float s;
  int32_t count, radius, tile_size;
  Ties ties;
  int32_t* nn;
  float* distance;  // null unless the trace records it

  void operator()(int64_t index) const {
#if PLOC_WINDOW_AVX512
    window_tile_avx512(clusters, s, count, radius, tile_size, ties, static_cast<int32_t>(index), nn, distance);
    return;
#elif PLOC_WINDOW_AVX2
    window_tile_avx2(clusters, s, count, radius, tile_size, ties, static_cast<int32_t>(index), nn, distance);
    return;
#endif
    const Tile w = tile_of(static_cast<int32_t>(index), tile_size, count, radius);
    thread_local std::vector<uint64_t> keys;
    thread_local std::vector<float> d, window;
    const int32_t size = w.w1 - w.w0;
    keys.assign(static_cast<size_t>(size), kNoCandidate);
    d.resize(static_cast<size_t>(w.e - w.w0));
    window.resize(6 * static_cast<size_t>(size));
    // The window's boxes in the normalised frame, struct of arrays, indexed by slot.
    float* lx = window.data() - w.w0;
    float *ly = lx + size, *lz = ly + size, *hx = lz + size, *hy = hx + size, *hz = hy + size;
    for (int32_t p = w.w0; p < w.w1; ++p) scale_box_into(clusters[p], s, p, lx, ly, lz, hx, hy, hz);
    uint64_t* key = keys.data() - w.w0;  // indexed by slot
    for (int32_t o = 1; o <= radius; ++o) {
      const int32_t p0 = std::max(w.w0, w.s - o), p1 = std::min(w.e, w.w1 - o);
      if (p0 >= p1) continue;
      float* dp = d.data() - p0;
      window_distances(dp, lx, ly, lz, hx, hy, hz, p0, p1, o);
      for (int32_t p = p0; p < p1; ++p) {  // p's candidate p + o
        const uint64_t k = pack_key(dp[p], forward_code(p, o, ties));
        key[p] = k < key[p] ? k : key[p];
      }
      for (int32_t p = p0; p < p1; ++p) {  // p + o's candidate p
        const uint64_t k = pack_key(dp[p], backward_code(p + o, o, ties));
        key[p + o] = k < key[p + o] ? k : key[p + o];
      }
    }
    for (int32_t i = w.s; i < w.e; ++i) {
      nn[i] = neighbour_of(i, key[i], ties);
      if (distance) distance[i] = key_distance(key[i]);
    }
  }
};
#endif

struct DirectSearch {
  const Cluster* clusters;
  float s;
  int32_t count, radius;
  Ties ties;
  int32_t* nn;
  float* distance;

  PLOC_HD void operator()(int64_t index) const {
    const int32_t i = static_cast<int32_t>(index);
    const uint64_t key = nearest_key_direct(clusters, i, count, radius, ties, s);
    nn[i] = neighbour_of(i, key, ties);
    if (distance) distance[i] = key_distance(key);
  }
};

#if !PLOC_CUDA
// Native: nn and (when recording) distance of the `count` clusters in `boxes`.
inline void nearest_neighbours(Context& ctx, const Cluster* clusters, float s, int32_t count, int32_t radius,
                               Ties ties, const Policy& policy, int32_t* nn, float* distance) {
  const int32_t r = std::min(radius, count - 1);
  if (policy.window_search) {
    const int32_t b = std::max(policy.search_tile, 1);
    const int32_t tiles = (count + b - 1) / b;
    for_each_index(ctx, "nearest_neighbours: window search", 0, tiles, WindowTileSearch{clusters, s, count, r, b, ties, nn, distance}, 1,
                   static_cast<int64_t>(count) * r / 4);
  } else {
    for_each_index(ctx, "nearest_neighbours: direct search", 0, count, DirectSearch{clusters, s, count, r, ties, nn, distance}, 256,
                   static_cast<int64_t>(count) * r);
  }
}
#endif

PLOC_DETAIL_END
