// Native only: the stable sort by 30-bit Morton code as an LSD radix sort of three 10-bit digits
// over (code, index) pairs, where Thrust's OpenMP sort would run eight 8-bit passes over 64-bit
// keys and their payload. The codes come in as uint32 (native/morton30.h writes them so). Stable,
// so equal codes keep input order: the order is (code, index), as CUB's radix sort gives the CUDA
// backend over the same bits. Each pass: per-chunk digit histograms, offsets by digit then chunk
// (which keeps it stable), then each chunk scatters its elements in order; a few chunks per
// thread, claimed dynamically (context.h for_each_index), so both cores share every pass even at
// 70k codes.
//
// A pair travels as one uint64, code above index, and the last pass writes the indices alone: a
// chunk's scatter writes 1024 streams, not 2048 (keys and indices apart), and each element is one
// store; measured 25% faster at 806k codes than the two arrays.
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

// The digit of pass `pass` (0 the lowest) of a code, or of a pair's code.
inline int radix_digit(uint32_t code, int pass) {
  return static_cast<int>((code >> (pass * kRadixBits)) & (kRadixBuckets - 1));
}
inline int radix_digit(uint64_t pair, int pass) { return radix_digit(static_cast<uint32_t>(pair >> 32), pass); }

// out[at] = value, and a request for the line a cache line past it: the next stores of the same
// digit go there, and 1024 such streams are more lines than L1 holds, so without the request each
// line's first store waits for it (measured 3-10% faster scatters at 806k and 10M codes). The
// address is only a hint (a prefetch never faults), so it may lie past the array's end.
template <class T>
void radix_put(T* out, int64_t at, T value) {
  __builtin_prefetch(reinterpret_cast<const void*>(reinterpret_cast<uintptr_t>(out + at) + 64), 1);
  out[at] = value;
}

inline void radix_sort_30(Context& ctx, const uint32_t* codes, int32_t* order, int64_t n) {
  const int64_t threads = std::max(1, omp_get_max_threads());
  const int64_t chunk = std::max(kRadixMinChunk, (n + 4 * threads - 1) / (4 * threads));
  const int64_t chunks = (n + chunk - 1) / chunk;
  DeviceArray<uint64_t> pairs_a(n, ctx, "radix sort pairs"), pairs_b(n, ctx, "radix sort pairs");
  uint64_t* const a = pairs_a.data();
  uint64_t* const b = pairs_b.data();
  std::vector<int64_t> offsets(static_cast<size_t>(chunks) * kRadixBuckets);
  // Per chunk: its digit histogram, then the chunk's first position per digit.
  const auto count = [&](int64_t c, const auto* in, int pass) {
    int64_t* h = offsets.data() + c * kRadixBuckets;
    std::fill(h, h + kRadixBuckets, 0);
    const int64_t end = std::min(n, (c + 1) * chunk);
    for (int64_t i = c * chunk; i < end; ++i) ++h[radix_digit(in[i], pass)];
  };
  const auto place = [&] {
    int64_t running = 0;
    for (int d = 0; d < kRadixBuckets; ++d)
      for (int64_t c = 0; c < chunks; ++c) {
        int64_t& slot = offsets[static_cast<size_t>(c) * kRadixBuckets + d];
        const int64_t k = slot;
        slot = running;
        running += k;
      }
  };
  // pass 0: codes (index = position) -> a; pass 1: a -> b; pass 2: b -> order, the indices.
  for (int pass = 0; pass < 3; ++pass) {
    for_each_index(
        ctx, "sort: radix histograms", 0, chunks,
        [&](int64_t c) {
          if (pass == 0) count(c, codes, 0);
          else count(c, pass == 1 ? a : b, pass);
        },
        1, n);
    place();
    for_each_index(
        ctx, "sort: radix scatter", 0, chunks,
        [&](int64_t c) {
          int64_t h[kRadixBuckets];
          std::copy_n(offsets.data() + c * kRadixBuckets, kRadixBuckets, h);
          const int64_t begin = c * chunk, end = std::min(n, (c + 1) * chunk);
          if (pass == 0) {
            for (int64_t i = begin; i < end; ++i) {
              const uint64_t pair = (static_cast<uint64_t>(codes[i]) << 32) | static_cast<uint64_t>(i);
              radix_put(a, h[radix_digit(codes[i], 0)]++, pair);
            }
          } else if (pass == 1) {
            for (int64_t i = begin; i < end; ++i) radix_put(b, h[radix_digit(a[i], 1)]++, a[i]);
          } else {
            for (int64_t i = begin; i < end; ++i)
              radix_put(order, h[radix_digit(b[i], 2)]++, static_cast<int32_t>(b[i]));
          }
        },
        1, n);
  }
}
#endif

PLOC_DETAIL_END
