// The input check of the boxes on the CUDA backend: one transform-reduce over the boxes, giving
// the first primitive reference/spec/scene.py would reject (or n) and the largest coordinate
// magnitude (the normalised frame's E). The native backend's check_boxes (native/input_check.h)
// gives the same summary from vectorised loops over the float bits.
#pragma once

#include <cmath>
#include <cstdint>

#include <thrust/iterator/counting_iterator.h>
#include <thrust/transform_reduce.h>

#include "context.h"

PLOC_DETAIL_BEGIN

struct BoxCheck {
  int64_t first_bad;  // n when every box is good
  float largest;      // the largest |coordinate| (of a good input)
};

struct SummariseBox {
  const float* boxes;
  int64_t n;
  PLOC_HD BoxCheck operator()(int64_t i) const {
    const float* b = boxes + 6 * i;
    float largest = 0.0f;
    bool bad = false;
    for (int k = 0; k < 6; ++k) {
      bad = bad || !isfinite(b[k]) || (b[k] == 0.0f && signbit(b[k]));
      const float a = fabsf(b[k]);
      largest = a > largest ? a : largest;
    }
    for (int k = 0; k < 3; ++k) bad = bad || b[k] > b[3 + k];
    return BoxCheck{bad ? i : n, largest};
  }
};
struct CombineChecks {
  PLOC_HD BoxCheck operator()(const BoxCheck& a, const BoxCheck& b) const {
    return BoxCheck{a.first_bad < b.first_bad ? a.first_bad : b.first_bad, a.largest > b.largest ? a.largest : b.largest};
  }
};

inline BoxCheck check_boxes(Context& ctx, const float* boxes, int64_t n) {
  const BoxCheck summary =
      thrust::transform_reduce(ctx.exec(), thrust::counting_iterator<int64_t>(0), thrust::counting_iterator<int64_t>(n),
                               SummariseBox{boxes, n}, BoxCheck{n, 0.0f}, CombineChecks{});
  ctx.launched("boxes: input check");
  return summary;
}

PLOC_DETAIL_END
