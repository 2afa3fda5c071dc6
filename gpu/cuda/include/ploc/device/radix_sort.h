// Native only: the stable sort by 30-bit Morton code as an LSD radix sort of three 10-bit digits
// over (code, index) pairs, where Thrust's OpenMP sort would run eight 8-bit passes over 64-bit
// keys and their payload. Stable, so equal codes keep input order: the order is (code, index),
// as CUB's radix sort gives the CUDA backend over the same bits. Each pass: per-chunk digit
// histograms, offsets by digit then chunk (which keeps it stable), then each chunk scatters its
// elements in order; chunks run on the OpenMP threads.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include "context.h"

PLOC_NAMESPACE_BEGIN

#if !PLOC_CUDA
constexpr int kRadixBits = 10;
constexpr int kRadixBuckets = 1 << kRadixBits;

inline void radix_sort_30(Context& ctx, const uint64_t* codes, int32_t* order, int64_t n) {
  const int64_t chunk = std::max<int64_t>(65536, (n + 63) / 64);
  const int64_t chunks = (n + chunk - 1) / chunk;
  DeviceArray<uint32_t> key_a(n, ctx, "radix sort keys"), key_b(n, ctx, "radix sort keys");
  DeviceArray<int32_t> index_b(n, ctx, "radix sort indices");
  std::vector<int64_t> offsets(static_cast<size_t>(chunks) * kRadixBuckets);
  const uint32_t* key_in = nullptr;  // pass 0 reads the codes themselves, with index = position
  const int32_t* index_in = nullptr;
  for (int pass = 0; pass < 3; ++pass) {
    const int shift = pass * kRadixBits;
    uint32_t* key_out = pass == 1 ? key_b.data() : key_a.data();
    int32_t* index_out = pass == 1 ? index_b.data() : order;
    auto key_of = [&](int64_t i) -> uint32_t {
      return key_in ? key_in[i] : static_cast<uint32_t>(codes[i]);
    };
    for_each_index(
        ctx, "sort: radix pass", 0, chunks,
        [&](int64_t c) {
          int64_t* h = offsets.data() + c * kRadixBuckets;
          std::fill(h, h + kRadixBuckets, 0);
          const int64_t end = std::min(n, (c + 1) * chunk);
          for (int64_t i = c * chunk; i < end; ++i) ++h[(key_of(i) >> shift) & (kRadixBuckets - 1)];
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
        ctx, "sort: radix pass", 0, chunks,
        [&](int64_t c) {
          int64_t* h = offsets.data() + c * kRadixBuckets;
          const int64_t end = std::min(n, (c + 1) * chunk);
          for (int64_t i = c * chunk; i < end; ++i) {
            const uint32_t k = key_of(i);
            const int64_t at = h[(k >> shift) & (kRadixBuckets - 1)]++;
            key_out[at] = k;
            index_out[at] = index_in ? index_in[i] : static_cast<int32_t>(i);
          }
        },
        1, n);
    key_in = key_out;
    index_in = index_out;
  }
}
#endif

PLOC_NAMESPACE_END
