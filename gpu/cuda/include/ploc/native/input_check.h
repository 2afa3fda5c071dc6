// Native only: the input check of the boxes (device/input_check.h's SummariseBox) as loops the compiler
// vectorises, one pass over the floats and one over the box pairs, per chunk on the OpenMP
// threads. The per-box functor reads the six floats of one box at a time (no vector lanes
// across boxes); here a chunk of 16,384 boxes is checked with integer tests on the bits:
//   not finite    |bits| >= 0x7F800000 (infinity and NaN)
//   -0.0          bits == 0x80000000 (canonical boxes have none, reference scene.py)
//   lo > hi       per axis, float32 comparison
// and the largest magnitude is the largest |bits| (the bit patterns of finite non-negative
// floats order like their values). Only a chunk holding a bad box is looked at again, one box at
// a time, for the first bad one: the same first_bad and largest as SummariseBox. With AVX2 both
// tests run in one pass, four boxes (three vectors) a step: each float's bit tests as above, and
// lo > hi as each lane's float against the float three after it (loaded at +3), kept in the
// lanes that hold a lo (position % 6 < 3): the same comparisons, so the same summary.
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <vector>

#if defined(__AVX2__)
#include <immintrin.h>
#endif

#include "../device/context.h"

PLOC_DETAIL_BEGIN

#if !PLOC_CUDA
constexpr int64_t kCheckChunk = 16384;  // boxes per task: 384 KiB of input

struct BoxCheck {
  int64_t first_bad;  // n when every box is good
  float largest;      // the largest |coordinate| (of a good input)
};

inline bool box_is_bad(const float* b) {
  bool bad = false;
  for (int k = 0; k < 6; ++k) {
    uint32_t u;
    std::memcpy(&u, b + k, 4);
    bad = bad || (u & 0x7FFFFFFFu) >= 0x7F800000u || u == 0x80000000u;
  }
  for (int k = 0; k < 3; ++k) bad = bad || b[k] > b[3 + k];
  return bad;
}

#if defined(__AVX2__)
// The bit tests of u[0, values) (values a multiple of 24) and lo > hi of its boxes, OR-ed and
// max-ed into the outputs; reads u[values, values + 3) too. Returns values.
inline int64_t check_x4(const uint32_t* u, int64_t values, uint32_t* largest, uint32_t* nonfinite,
                        uint32_t* negative_zero, uint32_t* unordered) {
  const __m256i magnitude = _mm256_set1_epi32(0x7FFFFFFF), finite_top = _mm256_set1_epi32(0x7F7FFFFF);
  const __m256i minus_zero = _mm256_set1_epi32(static_cast<int32_t>(0x80000000u));
  const __m256i lo_lanes[3] = {_mm256_setr_epi32(-1, -1, -1, 0, 0, 0, -1, -1),   // floats 0-7 of 4 boxes
                               _mm256_setr_epi32(-1, 0, 0, 0, -1, -1, -1, 0),    // 8-15
                               _mm256_setr_epi32(0, 0, -1, -1, -1, 0, 0, 0)};    // 16-23
  __m256i big = _mm256_setzero_si256(), bad_bits = _mm256_setzero_si256(), zero = _mm256_setzero_si256(),
          order = _mm256_setzero_si256();
  for (int64_t k = 0; k < values; k += 24)
    for (int j = 0; j < 3; ++j) {
      const __m256i x = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(u + k + 8 * j));
      const __m256i a = _mm256_and_si256(x, magnitude);  // |bits|, a non-negative int32
      big = _mm256_max_epu32(big, a);
      bad_bits = _mm256_or_si256(bad_bits, _mm256_cmpgt_epi32(a, finite_top));
      zero = _mm256_or_si256(zero, _mm256_cmpeq_epi32(x, minus_zero));
      const __m256 lo = _mm256_castsi256_ps(x);
      const __m256 hi = _mm256_loadu_ps(reinterpret_cast<const float*>(u + k + 8 * j + 3));
      const __m256i above = _mm256_castps_si256(_mm256_cmp_ps(lo, hi, _CMP_GT_OQ));
      order = _mm256_or_si256(order, _mm256_and_si256(lo_lanes[j], above));
    }
  alignas(32) uint32_t lanes[8];
  _mm256_store_si256(reinterpret_cast<__m256i*>(lanes), big);
  for (uint32_t v : lanes) *largest = v > *largest ? v : *largest;
  *nonfinite |= !_mm256_testz_si256(bad_bits, bad_bits);
  *negative_zero |= !_mm256_testz_si256(zero, zero);
  *unordered |= !_mm256_testz_si256(order, order);
  return values;
}
#endif

inline BoxCheck check_boxes(Context& ctx, const float* boxes, int64_t n) {
  const int64_t chunks = (n + kCheckChunk - 1) / kCheckChunk;
  std::vector<BoxCheck> partial(static_cast<size_t>(chunks));
  for_each_index(
      ctx, "boxes: input check", 0, chunks,
      [&](int64_t c) {
        const int64_t begin = c * kCheckChunk, end = std::min(n, begin + kCheckChunk);
        const uint32_t* u = reinterpret_cast<const uint32_t*>(boxes) + 6 * begin;
        const int64_t values = 6 * (end - begin);
        uint32_t largest = 0, nonfinite = 0, negative_zero = 0, unordered = 0;
        int64_t done = 0;  // values checked four boxes a step
#if defined(__AVX2__)
        // While the +3 loads stay inside the input (the last box's floats are the input's last).
        const int64_t whole = begin + (end - begin) / 4 * 4 < n ? values / 24 * 24 : (values - 1) / 24 * 24;
        done = check_x4(u, whole, &largest, &nonfinite, &negative_zero, &unordered);
#endif
        for (int64_t k = done; k < values; ++k) {
          const uint32_t a = u[k] & 0x7FFFFFFFu;
          largest = a > largest ? a : largest;
          nonfinite |= a >= 0x7F800000u;
          negative_zero |= u[k] == 0x80000000u;
        }
        const float* b = boxes + 6 * begin;
        for (int64_t i = done / 6; i < end - begin; ++i)
          unordered |= (b[6 * i] > b[6 * i + 3]) | (b[6 * i + 1] > b[6 * i + 4]) | (b[6 * i + 2] > b[6 * i + 5]);
        BoxCheck r{n, 0.0f};
        std::memcpy(&r.largest, &largest, 4);
        if (nonfinite | negative_zero | unordered)
          for (int64_t i = begin; i < end; ++i)
            if (box_is_bad(boxes + 6 * i)) {
              r.first_bad = i;
              break;
            }
        partial[static_cast<size_t>(c)] = r;
      },
      1, n);
  BoxCheck out{n, 0.0f};
  for (const BoxCheck& r : partial) {
    out.first_bad = std::min(out.first_bad, r.first_bad);
    out.largest = std::max(out.largest, r.largest);
  }
  return out;
}
#endif

PLOC_DETAIL_END
