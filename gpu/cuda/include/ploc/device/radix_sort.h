// Native only: the stable sort by 30-bit Morton code as an LSD radix sort of three 10-bit digits
// over (code, index) pairs, where Thrust's OpenMP sort would run eight 8-bit passes over 64-bit
// keys and their payload. The codes come in as uint32 (native/morton30.h writes them so), and
// the last pass writes the indices alone. Stable, so equal codes keep input order: the order is
// (code, index), as CUB's radix sort gives the CUDA backend over the same bits. Each pass:
// per-chunk digit histograms, offsets by digit then chunk (which keeps it stable), then each
// chunk scatters its elements in order; a few chunks per OpenMP thread, claimed dynamically
// (context.h for_each_index), so both cores share every pass even at 70k codes.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include "context.h"
#if !PLOC_CUDA
#include <omp.h>
#endif

PLOC_DETAIL_BEGIN

#if !PLOC_CUDA
constexpr int kRadixBits = 10;
constexpr int kRadixBuckets = 1 << kRadixBits;
constexpr int64_t kRadixMinChunk = 8192;  // below this a chunk's histogram costs more than it sorts

inline void radix_sort_30(Context& ctx, const uint32_t* codes, int32_t* order, int64_t n) {
  const int64_t threads = std::max(1, omp_get_max_threads());
  const int64_t chunk = std::max(kRadixMinChunk, (n + 4 * threads - 1) / (4 * threads));
  const int64_t chunks = (n + chunk - 1) / chunk;
  DeviceArray<uint32_t> key_a(n, ctx, "radix sort keys"), key_b(n, ctx, "radix sort keys");
  DeviceArray<int32_t> index_b(n, ctx, "radix sort indices");
  std::vector<int64_t> offsets(static_cast<size_t>(chunks) * kRadixBuckets);
  for (int pass = 0; pass < 3; ++pass) {
    const int shift = pass * kRadixBits;
    //   pass  keys in  indices in  keys out  indices out
    //   0     codes    position    key_a     order
    //   1     key_a    order       key_b     index_b
    //   2     key_b    index_b     -         order
    const uint32_t* key_in = pass == 0 ? codes : pass == 1 ? key_a.data() : key_b.data();
    const int32_t* index_in = pass == 0 ? nullptr : pass == 1 ? order : index_b.data();
    uint32_t* key_out = pass == 0 ? key_a.data() : pass == 1 ? key_b.data() : nullptr;
    int32_t* index_out = pass == 1 ? index_b.data() : order;
    for_each_index(
        ctx, "sort: radix histograms", 0, chunks,
        [&](int64_t c) {
          int64_t* h = offsets.data() + c * kRadixBuckets;
          std::fill(h, h + kRadixBuckets, 0);
          const int64_t end = std::min(n, (c + 1) * chunk);
          for (int64_t i = c * chunk; i < end; ++i) ++h[(key_in[i] >> shift) & (kRadixBuckets - 1)];
        },
        1, n);
    int64_t running = 0;
    for (int d = 0; d < kRadixBuckets; ++d)
      for (int64_t c = 0; c < chunks; ++c) {
        int64_t& slot = offsets[static_cast<size_t>(c) * kRadixBuckets + d];
        const int64_t count = slot;
        slot = running;
        running += count;
      }
    for_each_index(
        ctx, "sort: radix scatter", 0, chunks,
        [&](int64_t c) {
          int64_t* h = offsets.data() + c * kRadixBuckets;
          const int64_t begin = c * chunk, end = std::min(n, (c + 1) * chunk);
          if (pass == 0) {
            for (int64_t i = begin; i < end; ++i) {
              const uint32_t k = key_in[i];
              const int64_t at = h[(k >> shift) & (kRadixBuckets - 1)]++;
              key_out[at] = k;
              index_out[at] = static_cast<int32_t>(i);
            }
          } else if (key_out) {
            for (int64_t i = begin; i < end; ++i) {
              const uint32_t k = key_in[i];
              const int64_t at = h[(k >> shift) & (kRadixBuckets - 1)]++;
              key_out[at] = k;
              index_out[at] = index_in[i];
            }
          } else {
            for (int64_t i = begin; i < end; ++i)
              index_out[h[(key_in[i] >> shift) & (kRadixBuckets - 1)]++] = index_in[i];
          }
        },
        1, n);
  }
}
#endif

PLOC_DETAIL_END
