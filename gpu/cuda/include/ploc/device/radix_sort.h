// Native only: the stable sort by 30-bit Morton code, a radix sort of three 10-bit digits over
// (code, index) pairs, where Thrust's OpenMP sort would run eight 8-bit passes over 64-bit keys
// and their payload. The codes come in as uint32 (native/morton30.h writes them so). Stable, so
// equal codes keep input order: the order is (code, index), as CUB's radix sort gives the CUDA
// backend over the same bits. Two ways, the same order:
//
// - lsd_sort_30, below kMsdMinCodes codes: three LSD passes over the whole array, whose two pair
//   arrays (16 bytes a code) then stay in the caches.
// - msd_sort_30, from kMsdMinCodes on, where those arrays stream through memory three times,
//   each scattered store paying a read for ownership too: one pass over the codes splits the
//   pairs by their top digit into 1024 buckets, then each bucket sorts by its two low digits with
//   two LSD passes through scratch buffers that stay in the core's L2 cache, and its indices go
//   to `order` in one sequential copy; only the split streams through memory. Measured (best of
//   9, three runs each, load 2.5; ms, LSD / MSD): igea 269k 1.84-2.08 / 1.82-2.92, igea_x2 537k
//   3.98-4.32 / 2.97-4.48, bunny_x8 556k 4.11-4.96 / 5.15-5.48, igea_x3 806k 6.21-6.80 /
//   5.99-6.17, and at load 2.7 igea_x6 1.6M 9.00 / 7.19, dragon_res2_x50 10M 65.8 / 41.7.
//
// Why MSD gives the same order: a pair is the uint64 code << 32 | index, so the (code, index)
// order is the ascending order of these distinct keys. The split is stable, so a bucket holds its
// keys in index order, and every key of bucket d is below every key of bucket d + 1; two stable
// LSD passes order a bucket by (its low 20 bits, then its input order, which is index order), and
// the top digit is equal within a bucket, so that is the key order. A scene whose codes crowd into
// one top digit (a small detailed object in a large empty frame) would make one bucket too big
// for the cache and for one thread: then lsd_sort_30 runs instead, as fast on any distribution.
//
// Every pass, global or in a bucket, is a stable counting scatter in lanes: the elements are cut
// into contiguous lanes, each with its own digit counts turned into positions (digit by digit,
// lanes in order within a digit, which keeps it stable), and the scatter steps kRadixLanes lanes
// together. Neighbouring triangles share their high digits, so consecutive elements often have
// the same digit, and one counter incremented on consecutive elements waits for its own last
// store each time: four lanes interleaved put other lanes' work between those increments
// (measured per in-bucket pass on igea_x3 and dragon_res2_x50: 8 cycles an element with one
// lane, 3.1-3.9 with four; the three LSD passes at 806k codes: 4.96 ms with one, 3.35 with four;
// at 10M codes the split 29.5 ms with one, 22.6 with four, at load 3). The global passes
// give each thread a few chunks of four lanes, claimed dynamically (context.h for_each_index), so
// both cores share every pass even at 70k codes. A pair travels as one uint64, code above index,
// so a lane writes one stream per digit, not two (keys and indices apart), and each element is
// one store (measured 25% faster at 806k codes).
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
constexpr int kRadixPasses = 3;                // 30 bits
constexpr int kRadixLanes = 4;                 // per in-bucket pass 1 lane 8 cycles an element, 2: 6-8, 4: 3.1-3.9, 8: 3.2-4.0
constexpr int64_t kRadixMinChunk = 8192;       // below this a chunk's counts cost more than it sorts
constexpr int64_t kMsdMinCodes = 640 * 1024;  // the crossover, between 556k and 806k codes (above)
// The largest bucket msd_sort_30 takes, 512 KB of pairs: a larger one and its scratch would spill
// from the L2 cache (512 KB a core here) to L3, and would hold one thread long (dragon_res2_x50's
// largest of 899 buckets holds 24,884 pairs, its average 11,264).
constexpr int64_t kBucketInCache = 64 * 1024;

// One row of digit counts, or of positions. Positions are int32: a build has at most 2^30 - 1
// primitives (config.h kMaxPrimitives).
struct DigitRow {
  int32_t at[kRadixBuckets];
  int32_t& operator[](int d) { return at[d]; }
  int32_t operator[](int d) const { return at[d]; }
};

// The digit of pass `pass` (0 the lowest) of a code, or of a pair's code.
inline int radix_digit(uint32_t code, int pass) {
  return static_cast<int>((code >> (pass * kRadixBits)) & (kRadixBuckets - 1));
}
inline int radix_digit(uint64_t pair, int pass) { return radix_digit(static_cast<uint32_t>(pair >> 32), pass); }

inline uint64_t radix_pair(uint32_t code, int64_t index) {
  return (static_cast<uint64_t>(code) << 32) | static_cast<uint64_t>(index);
}

// out[at] = value, and a request for the line a cache line past it: the next stores of the same
// digit go there, and a global pass's thousands of streams are more lines than L1 holds, so
// without the request each line's first store waits for it (measured 3-10% faster scatters at
// 806k and 10M codes). The address is only a hint (a prefetch never faults), so it may lie past
// the array's end.
template <class T>
void radix_put(T* out, int64_t at, T value) {
  __builtin_prefetch(reinterpret_cast<const void*>(reinterpret_cast<uintptr_t>(out + at) + 64), 1);
  out[at] = value;
}

// Lanes: lane l is the elements [at[l], at[l + 1]). f(l, i) for every element, the lanes stepped
// together while all have elements, each lane in index order.
struct Lanes {
  int64_t at[kRadixLanes + 1];
};
inline Lanes equal_lanes(int64_t begin, int64_t count) {  // quarters, the last taking the remainder
  Lanes lanes;
  for (int l = 0; l < kRadixLanes; ++l) lanes.at[l] = begin + count / kRadixLanes * l;
  lanes.at[kRadixLanes] = begin + count;
  return lanes;
}
template <class F>
void for_each_in_lanes(const Lanes& lanes, F f) {
  int64_t together = lanes.at[1] - lanes.at[0];
  for (int l = 1; l < kRadixLanes; ++l) together = std::min(together, lanes.at[l + 1] - lanes.at[l]);
  for (int64_t j = 0; j < together; ++j)
    for (int l = 0; l < kRadixLanes; ++l) f(l, lanes.at[l] + j);
  for (int l = 0; l < kRadixLanes; ++l)
    for (int64_t i = lanes.at[l] + together; i < lanes.at[l + 1]; ++i) f(l, i);
}

inline void clear_rows(DigitRow* rows) {
  for (int l = 0; l < kRadixLanes; ++l) std::fill_n(rows[l].at, kRadixBuckets, 0);
}

// rows[l][d] = the elements of lane l whose digit(i) is d.
template <class Digit>
void count_lanes(const Lanes& lanes, DigitRow* rows, Digit digit) {
  clear_rows(rows);
  for_each_in_lanes(lanes, [&](int l, int64_t i) { ++rows[l][digit(i)]; });
}

// Counts become first positions: digits in order, the rows in order within a digit. Rows are the
// lanes of the chunks in index order, so this keeps every scatter stable.
inline void place_rows(DigitRow* rows, int64_t count_rows) {
  int32_t base[kRadixBuckets] = {};
  for (int64_t r = 0; r < count_rows; ++r)
    for (int d = 0; d < kRadixBuckets; ++d) base[d] += rows[r][d];
  int32_t running = 0;
  for (int d = 0; d < kRadixBuckets; ++d) {
    const int32_t k = base[d];
    base[d] = running;
    running += k;
  }
  for (int64_t r = 0; r < count_rows; ++r)
    for (int d = 0; d < kRadixBuckets; ++d) {
      const int32_t k = rows[r][d];
      rows[r][d] = base[d];
      base[d] += k;
    }
}

// put(at[l][digit(i)]++, i) for every element, lanes stepped together.
template <class Digit, class Put>
void scatter_lanes(const Lanes& lanes, DigitRow* at, Digit digit, Put put) {
  for_each_in_lanes(lanes, [&](int l, int64_t i) { put(at[l][digit(i)]++, i); });
}

// One stable scatter over all n elements, in chunks of kRadixLanes lanes shared by the threads:
// count() (then digit_begin tells where each digit's run begins), then scatter().
class RadixPlan {
 public:
  explicit RadixPlan(int64_t n) : n_(n) {
    const int64_t threads = std::max(1, omp_get_max_threads());
    chunk_ = std::max(kRadixMinChunk, (n + 4 * threads - 1) / (4 * threads));
    chunks_ = (n + chunk_ - 1) / chunk_;
    rows_.resize(static_cast<size_t>(chunks_ * kRadixLanes));
  }
  template <class Digit>
  void count(Context& ctx, const char* what, Digit digit) {
    for_each_index(ctx, what, 0, chunks_, [&](int64_t c) { count_lanes(lanes(c), rows(c), digit); }, 1, n_);
    place_rows(rows_.data(), chunks_ * kRadixLanes);
  }
  int64_t digit_begin(int d) const { return rows_[0][d]; }  // the first lane's first position
  template <class Digit, class Put>
  void scatter(Context& ctx, const char* what, Digit digit, Put put) {
    for_each_index(
        ctx, what, 0, chunks_,
        [&](int64_t c) {
          DigitRow at[kRadixLanes];  // a copy: the plan stays valid, and the counters sit on this thread's stack
          std::copy_n(rows(c), kRadixLanes, at);
          scatter_lanes(lanes(c), at, digit, put);
        },
        1, n_);
  }

 private:
  Lanes lanes(int64_t c) const { return equal_lanes(c * chunk_, std::min(n_, (c + 1) * chunk_) - c * chunk_); }
  DigitRow* rows(int64_t c) { return rows_.data() + c * kRadixLanes; }
  int64_t n_, chunk_, chunks_;
  std::vector<DigitRow> rows_;
};

// Three LSD passes over the whole array: codes (index = position) -> a -> b -> order.
inline void lsd_sort_30(Context& ctx, const uint32_t* codes, int32_t* order, int64_t n) {
  DeviceArray<uint64_t> pairs_a(n, ctx, "radix sort pairs"), pairs_b(n, ctx, "radix sort pairs");
  uint64_t* const a = pairs_a.data();
  uint64_t* const b = pairs_b.data();
  RadixPlan plan(n);
  plan.count(ctx, "sort: radix counts", [&](int64_t i) { return radix_digit(codes[i], 0); });
  plan.scatter(ctx, "sort: radix scatter", [&](int64_t i) { return radix_digit(codes[i], 0); },
               [&](int32_t at, int64_t i) { radix_put(a, at, radix_pair(codes[i], i)); });
  plan.count(ctx, "sort: radix counts", [&](int64_t i) { return radix_digit(a[i], 1); });
  plan.scatter(ctx, "sort: radix scatter", [&](int64_t i) { return radix_digit(a[i], 1); },
               [&](int32_t at, int64_t i) { radix_put(b, at, a[i]); });
  plan.count(ctx, "sort: radix counts", [&](int64_t i) { return radix_digit(b[i], 2); });
  plan.scatter(ctx, "sort: radix scatter", [&](int64_t i) { return radix_digit(b[i], 2); },
               [&](int32_t at, int64_t i) { radix_put(order, at, static_cast<int32_t>(b[i])); });
}

// A thread's buffers for the buckets it sorts (768 KB, kept for the thread's life), reused for
// every bucket so that they stay in its cache and their scattered stores cost no memory traffic.
struct BucketScratch {
  std::vector<uint64_t> pairs = std::vector<uint64_t>(kBucketInCache);
  std::vector<int32_t> order = std::vector<int32_t>(kBucketInCache);
};

// One bucket of the split: `count` pairs in index order sharing their top digit, sorted by the
// two low digits into `out` as indices. Both passes scatter into the thread's scratch, and the
// sorted indices then go to `out` in one sequential copy: scattered straight into `out`, each
// store met a line not yet in cache (measured per element on dragon_res2_x50's buckets: 13.5
// cycles against 11.3 through the scratch, on igea_x3's 15.4 against 14.4). Each pass counts its
// own input, in cache by then: counting both digits in the first pass's one read (its lanes for
// the second pass known from the low digit) measured 5-10% slower, its two sets of lane counters
// filling the L1 cache.
inline void sort_bucket(const uint64_t* in, int64_t count, BucketScratch& scratch, int32_t* out) {
  uint64_t* const pairs = scratch.pairs.data();
  int32_t* const order = scratch.order.data();
  const Lanes lanes = equal_lanes(0, count);
  DigitRow at[kRadixLanes];
  const auto low = [&](int64_t i) { return radix_digit(in[i], 0); };
  count_lanes(lanes, at, low);
  place_rows(at, kRadixLanes);
  scatter_lanes(lanes, at, low, [&](int32_t to, int64_t i) { pairs[to] = in[i]; });
  const auto middle = [&](int64_t i) { return radix_digit(pairs[i], 1); };
  count_lanes(lanes, at, middle);
  place_rows(at, kRadixLanes);
  scatter_lanes(lanes, at, middle, [&](int32_t to, int64_t i) { order[to] = static_cast<int32_t>(pairs[i]); });
  std::copy_n(order, count, out);
}

// The split by the top digit, then every bucket in cache; false, having written nothing to
// `order`, when the largest bucket would not fit the cache (the caller sorts by lsd_sort_30).
inline bool msd_sort_30(Context& ctx, const uint32_t* codes, int32_t* order, int64_t n) {
  constexpr int top = kRadixPasses - 1;
  const auto digit = [&](int64_t i) { return radix_digit(codes[i], top); };
  RadixPlan plan(n);
  plan.count(ctx, "sort: top digit counts", digit);
  std::vector<int64_t> bucket(kRadixBuckets + 1, n);  // bucket d is [bucket[d], bucket[d + 1])
  for (int d = 0; d < kRadixBuckets; ++d) bucket[d] = plan.digit_begin(d);
  int64_t largest = 0;
  for (int d = 0; d < kRadixBuckets; ++d) largest = std::max(largest, bucket[d + 1] - bucket[d]);
  if (largest > kBucketInCache) return false;

  DeviceArray<uint64_t> split(n, ctx, "radix sort pairs");
  uint64_t* const pairs = split.data();
  plan.scatter(ctx, "sort: top digit split", digit,
               [&](int32_t at, int64_t i) { radix_put(pairs, at, radix_pair(codes[i], i)); });
  for_each_index(
      ctx, "sort: buckets", 0, kRadixBuckets,
      [&](int64_t d) {
        const int64_t begin = bucket[d], count = bucket[d + 1] - begin;
        if (count == 0) return;
        thread_local BucketScratch scratch;
        sort_bucket(pairs + begin, count, scratch, order + begin);
      },
      1, n);
  return true;
}

inline void radix_sort_30(Context& ctx, const uint32_t* codes, int32_t* order, int64_t n) {
  if (n < kMsdMinCodes || !msd_sort_30(ctx, codes, order, n)) lsd_sort_30(ctx, codes, order, n);
}
#endif

PLOC_DETAIL_END
