// Native only: the input check of the boxes (device/input_check.h's SummariseBox) as loops the compiler
// vectorises, one pass over the floats and one over the box pairs, per chunk on the OpenMP
// threads. The per-box functor reads the six floats of one box at a time (no vector lanes
// across boxes); here a chunk of 16,384 boxes is checked with integer tests on the bits:
//   not finite    |bits| >= 0x7F800000 (infinity and NaN)
//   -0.0          bits == 0x80000000 (canonical boxes have none, reference scene.py)
//   lo > hi       per axis, float32 comparison
// and the largest magnitude is the largest |bits| (the bit patterns of finite non-negative
// floats order like their values). Only a chunk holding a bad box is looked at again, one box at
// a time, for the first bad one: the same first_bad and largest as SummariseBox.
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <vector>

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

inline BoxCheck check_boxes(Context& ctx, const float* boxes, int64_t n) {
  const int64_t chunks = (n + kCheckChunk - 1) / kCheckChunk;
  std::vector<BoxCheck> partial(static_cast<size_t>(chunks));
  for_each_index(
      ctx, "boxes: input check", 0, chunks,
      [&](int64_t c) {
        const int64_t begin = c * kCheckChunk, end = std::min(n, begin + kCheckChunk);
        const uint32_t* u = reinterpret_cast<const uint32_t*>(boxes) + 6 * begin;
        const int64_t values = 6 * (end - begin);
        uint32_t largest = 0, nonfinite = 0, negative_zero = 0;
        for (int64_t k = 0; k < values; ++k) {
          const uint32_t a = u[k] & 0x7FFFFFFFu;
          largest = a > largest ? a : largest;
          nonfinite |= a >= 0x7F800000u;
          negative_zero |= u[k] == 0x80000000u;
        }
        uint32_t unordered = 0;
        const float* b = boxes + 6 * begin;
        for (int64_t i = 0; i < end - begin; ++i)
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
