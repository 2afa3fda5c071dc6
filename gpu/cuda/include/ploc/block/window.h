// The pieces of the nearest-neighbour search every schedule shares (docs/design.md §1, step 4a).
//
// A candidate j of cluster i is ranked by the 64-bit key (distance bits << 32 | tie code), so the
// nearest neighbour is the candidate with the smallest key, and an atomicMin on the GPU or a
// plain min on the CPU finds it in any order. Distances are float32 >= +0.0 (never -0.0: see
// geometry.h), and the bit patterns of non-negative floats order like their values, so the key
// order is exactly the reference's (d(i, j), tie key) order (sequential.tie_key):
//
//   robust: code = (|j - i| << 1) | side, side 0 for the preferred side (even i: j > i;
//           odd i: j < i), so the nearer offset wins, then the preferred side
//   paper:  code = j, so the lowest index wins
//
//   key  63 ........... 32 31 ................. 1   0
//        | distance bits  |  offset |j - i|      | side |   (robust)
//        | distance bits  |  j                          |   (paper)
//
// The code names j relative to i, so each cluster decodes its own neighbour from its own key.
#pragma once

#include <cstdint>
#include <cstring>

#include "../config.h"
#include "../geometry.h"
#include "../system.h"

PLOC_DETAIL_BEGIN

// One slot of the cluster array: the node id and the node's box in input coordinates (so a merge
// writes the new node's box without reading its children's). 32 bytes: two float4 loads on the
// GPU, half a cache line on the CPU. Distances scale the boxes into the normalised frame as they
// load them: s·min(a, b) and min(s·a, s·b) are the same value (rounding is monotone), so the
// distances are the reference's, bit for bit.
struct alignas(16) Cluster {
  float lo[3];
  int32_t id;
  float hi[3];
  int32_t unused;
};
static_assert(sizeof(Cluster) == 32, "a cluster is two float4");

constexpr uint64_t kNoCandidate = ~0ull;

PLOC_HD uint32_t float_bits(float f) {
#if defined(__CUDA_ARCH__)
  return __float_as_uint(f);
#else
  uint32_t u;
  std::memcpy(&u, &f, sizeof u);
  return u;
#endif
}

PLOC_HD float bits_float(uint32_t u) {
#if defined(__CUDA_ARCH__)
  return __uint_as_float(u);
#else
  float f;
  std::memcpy(&f, &u, sizeof f);
  return f;
#endif
}

PLOC_HD uint64_t pack_key(float distance, uint32_t code) {
  return (static_cast<uint64_t>(float_bits(distance)) << 32) | code;
}

// Code of candidate p + o in the key of cluster p.
PLOC_HD uint32_t forward_code(int32_t p, int32_t o, Ties ties) {
  return ties == Ties::paper ? static_cast<uint32_t>(p + o)
                             : (static_cast<uint32_t>(o) << 1) | static_cast<uint32_t>(p & 1);
}

// Code of candidate q - o in the key of cluster q.
PLOC_HD uint32_t backward_code(int32_t q, int32_t o, Ties ties) {
  return ties == Ties::paper ? static_cast<uint32_t>(q - o)
                             : (static_cast<uint32_t>(o) << 1) | static_cast<uint32_t>((q & 1) ^ 1);
}

PLOC_HD int32_t neighbour_of(int32_t i, uint64_t key, Ties ties) {
  const uint32_t code = static_cast<uint32_t>(key);
  if (ties == Ties::paper) return static_cast<int32_t>(code);
  const int32_t o = static_cast<int32_t>(code >> 1);
  const bool forward = (code & 1u) == static_cast<uint32_t>(i & 1);
  return forward ? i + o : i - o;
}

PLOC_HD float key_distance(uint64_t key) { return bits_float(static_cast<uint32_t>(key >> 32)); }

PLOC_HD float cluster_distance(const Cluster* c, int32_t p, int32_t q, float s) {
  const Cluster &a = c[p], &b = c[q];
  return union_area(a.lo[0] * s, a.lo[1] * s, a.lo[2] * s, a.hi[0] * s, a.hi[1] * s, a.hi[2] * s, b.lo[0] * s,
                    b.lo[1] * s, b.lo[2] * s, b.hi[0] * s, b.hi[1] * s, b.hi[2] * s);
}

// Slot k of a window's six box rows (struct of arrays) in the normalised frame, as the CPU tiles
// keep them: the cluster's box scaled as cluster_distance scales it.
PLOC_HD void scale_box_into(const Cluster& c, float s, int64_t k, float* lx, float* ly, float* lz, float* hx,
                            float* hy, float* hz) {
  lx[k] = c.lo[0] * s;
  ly[k] = c.lo[1] * s;
  lz[k] = c.lo[2] * s;
  hx[k] = c.hi[0] * s;
  hy[k] = c.hi[1] * s;
  hz[k] = c.hi[2] * s;
}

// The direct schedule: cluster i evaluates all its 2r candidates itself (no shared window).
PLOC_HD uint64_t nearest_key_direct(const Cluster* b, int32_t i, int32_t count, int32_t radius, Ties ties,
                                    float s) {
  uint64_t best = kNoCandidate;
  const int32_t lo = i - radius > 0 ? i - radius : 0;
  const int32_t hi = i + radius < count - 1 ? i + radius : count - 1;
  for (int32_t j = lo; j <= hi; ++j) {
    if (j == i) continue;
    const uint32_t code = j > i ? forward_code(i, j - i, ties) : backward_code(i, i - j, ties);
    const uint64_t key = pack_key(cluster_distance(b, i, j, s), code);
    best = key < best ? key : best;
  }
  return best;
}

// The window of one tile of B clusters [s, e): boxes [w0, w1) = [s - r, e + r) clipped to the
// array. Every pair (p, p + o), 1 <= o <= r, that touches the tile has p in [max(w0, s - o), e)
// and p + o < w1; evaluating each once and offering it to both ends costs (B + r)·r distances
// instead of 2·B·r.
struct Tile {
  int32_t s, e, w0, w1;
};

PLOC_HD Tile tile_of(int32_t t, int32_t tile_size, int32_t count, int32_t radius) {
  Tile w;
  w.s = t * tile_size;
  w.e = w.s + tile_size < count ? w.s + tile_size : count;
  w.w0 = w.s - radius > 0 ? w.s - radius : 0;
  w.w1 = w.e + radius < count ? w.e + radius : count;
  return w;
}

PLOC_DETAIL_END
