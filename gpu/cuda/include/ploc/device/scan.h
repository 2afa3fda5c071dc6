// Exclusive scans of uint64 values produced per index, for the passes that scan once per build
// (the collapse's compaction). CUDA: Thrust's scan (CUB's decoupled look-back) on the stream.
// Native: Thrust's OpenMP system scans sequentially, so the scan runs in the same three tile
// phases as the merge pass (tile sums, a scan of the sums, each tile from its offset).
#pragma once

#include <cstdint>
#include <vector>

#include <thrust/for_each.h>
#include <thrust/iterator/counting_iterator.h>
#include <thrust/iterator/transform_iterator.h>
#include <thrust/scan.h>

#include "context.h"

PLOC_DETAIL_BEGIN

constexpr int32_t kScanTile = 8192;

#if !PLOC_CUDA
template <class Value>
struct TileSum {
  Value value;
  int64_t n;
  uint64_t* sums;
  void operator()(int64_t t) const {
    uint64_t s = 0;
    const int64_t end = std::min<int64_t>(n, (t + 1) * kScanTile);
    for (int64_t i = t * kScanTile; i < end; ++i) s += value(i);
    sums[t] = s;
  }
};
template <class Value>
struct TileScan {
  Value value;
  int64_t n;
  const uint64_t* offsets;
  uint64_t* out;
  void operator()(int64_t t) const {
    uint64_t s = offsets[t];
    const int64_t end = std::min<int64_t>(n, (t + 1) * kScanTile);
    for (int64_t i = t * kScanTile; i < end; ++i) {
      out[i] = s;
      s += value(i);
    }
  }
};
#endif

// Zero past the end, so a scan of n + 1 elements leaves the total in out[n].
template <class Value>
struct Guarded {
  Value value;
  int64_t n;
  PLOC_HD uint64_t operator()(int64_t i) const { return i < n ? value(i) : 0; }
};

// out[i] = value(0) + ... + value(i - 1) for i <= n (out holds n + 1 entries); returns the total.
// `value` is a PLOC_HD functor of the index; `what` names the pass (Context::launched).
template <class Value>
uint64_t exclusive_scan(Context& ctx, const char* what, Value value, int64_t n, uint64_t* out) {
#if PLOC_CUDA
  auto in = thrust::make_transform_iterator(thrust::counting_iterator<int64_t>(0), Guarded<Value>{value, n});
  thrust::exclusive_scan(ctx.exec(), in, in + n + 1, out, uint64_t{0});
  ctx.launched(what);
  uint64_t total = 0;
  download(ctx, &total, out + n, 1);
  return total;
#else
  (void)what;
  const int64_t tiles = (n + kScanTile - 1) / kScanTile;
  std::vector<uint64_t> sums(static_cast<size_t>(tiles));
  for_each_index(ctx, "scan: tile sums", 0, tiles, TileSum<Value>{value, n, sums.data()}, 1);
  uint64_t total = 0;
  for (auto& s : sums) {
    const uint64_t v = s;
    s = total;
    total += v;
  }
  for_each_index(ctx, "scan: tiles", 0, tiles, TileScan<Value>{value, n, sums.data(), out}, 1);
  out[n] = total;
  return total;
#endif
}

PLOC_DETAIL_END
