// Float32 geometry, mirrored operation for operation from reference/spec/geometry.py.
//
// Every formula has exactly one evaluation order, the reference's. Both backends are compiled
// without contraction into FMA (-ffp-contract=off here, -fmad=false in nvcc) and without fast
// math, so each line below rounds exactly as numpy's float32 does.
#pragma once

#include <cmath>

#include "system.h"

PLOC_DETAIL_BEGIN

// ploc.reference.spec.geometry.FRAME_EXPONENT_LIMIT: the frame scale 2^-E stays a normal float32.
constexpr int kFrameExponentLimit = 126;

// E such that max |coordinate| · 2^-E lies in [0.5, 1), clamped to ±126; 0 for all zeros.
inline int frame_exponent(float largest) {
  if (largest == 0.0f) return 0;
  int e = 0;
  std::frexp(largest, &e);
  return e < -kFrameExponentLimit ? -kFrameExponentLimit : (e > kFrameExponentLimit ? kFrameExponentLimit : e);
}

// s = 2^-E, exact since E is clamped to the normal range.
inline float frame_scale(int exponent) { return std::ldexp(1.0f, -exponent); }

// sequential.union: `a if a < b else b`, so on equal values the second box's value is taken.
PLOC_HD float union_lo(float a, float b) { return a < b ? a : b; }
PLOC_HD float union_hi(float a, float b) { return a > b ? a : b; }

// geometry.centroid: lo·0.5 + hi·0.5 (never overflows, unlike (lo + hi)·0.5).
PLOC_HD float centroid(float lo, float hi) { return lo * 0.5f + hi * 0.5f; }

// geometry.surface_area_xyz: SA = 2·((dx·dy + dy·dz) + dz·dx).
PLOC_HD float surface_area(float lx, float ly, float lz, float hx, float hy, float hz) {
  const float dx = hx - lx, dy = hy - ly, dz = hz - lz;
  return 2.0f * ((dx * dy + dy * dz) + dz * dx);
}

// sequential.distance: d(i, j) = SA(box_i ∪ box_j). The union's choice between equal values only
// decides the sign of a zero, which no difference hi - lo (and so no area) can see: the distance
// is the same bit pattern whichever box comes first, so one evaluation serves both clusters.
PLOC_HD float union_area(float alx, float aly, float alz, float ahx, float ahy, float ahz,
                         float blx, float bly, float blz, float bhx, float bhy, float bhz) {
  return surface_area(union_lo(alx, blx), union_lo(aly, bly), union_lo(alz, blz),
                      union_hi(ahx, bhx), union_hi(ahy, bhy), union_hi(ahz, bhz));
}

PLOC_DETAIL_END
