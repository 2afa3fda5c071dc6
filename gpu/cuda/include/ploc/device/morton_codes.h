// Steps 1-3: the normalised frame, Morton codes, and the sort by (code, primitive index).
//
// Mirrors sequential.py: boxes scaled by s = 2^-E into the normalised frame, centroids
// lo·0.5 + hi·0.5 there, the centroid bounds, then per-axis quantisation and interleaving
// (morton.h). The sort is stable on the code with the primitive index as payload, so equal codes
// keep input order: exactly the key (code, index). CUDA sorts with CUB's radix sort over the
// code's bits only; the native backend with a three-pass radix sort for 30-bit codes
// (radix_sort.h) and Thrust's parallel stable sort on OpenMP for 63-bit ones.
// Extended codes (Config.morton_extended) also reduce the scene box in the normalised frame, for
// the size scale, and read each box's size; "nonflat" (Config.morton_axes) rebuilds the frame
// without its flat axes (morton.h). Both as sequential.morton_codes does.
#pragma once

#include <cmath>
#include <cstdint>

#include <thrust/reduce.h>
#include <thrust/sequence.h>
#include <thrust/sort.h>
#include <thrust/transform.h>
#include <thrust/transform_reduce.h>

#include "../config.h"
#include "../geometry.h"
#include "../morton.h"
#include "context.h"
#include "radix_sort.h"

#if PLOC_CUDA
#include <cub/device/device_radix_sort.cuh>
#endif

PLOC_DETAIL_BEGIN

struct Bounds {
  float lo[3], hi[3];
};

// The centroid of box i in the normalised frame, as sequential.morton_codes computes it.
PLOC_HD void frame_centroid(const float* boxes, int64_t i, float s, float c[3]) {
  for (int a = 0; a < 3; ++a) c[a] = centroid(boxes[6 * i + a] * s, boxes[6 * i + 3 + a] * s);
}

struct CentroidBounds {
  const float* boxes;
  float s;
  PLOC_HD Bounds operator()(int64_t i) const {
    float c[3];
    frame_centroid(boxes, i, s, c);
    return Bounds{{c[0], c[1], c[2]}, {c[0], c[1], c[2]}};
  }
};
// Min and max are exact, so any reduction order gives the same bounds (up to the sign of a zero,
// which make_frame's + 0.0 removes).
struct MergeBounds {
  PLOC_HD Bounds operator()(const Bounds& a, const Bounds& b) const {
    Bounds r;
    for (int k = 0; k < 3; ++k) {
      r.lo[k] = a.lo[k] < b.lo[k] ? a.lo[k] : b.lo[k];
      r.hi[k] = a.hi[k] > b.hi[k] ? a.hi[k] : b.hi[k];
    }
    return r;
  }
};

// Box i in the normalised frame (extended codes: the scene box is their union).
struct FrameBox {
  const float* boxes;
  float s;
  PLOC_HD Bounds operator()(int64_t i) const {
    Bounds r;
    for (int a = 0; a < 3; ++a) {
      r.lo[a] = boxes[6 * i + a] * s;
      r.hi[a] = boxes[6 * i + 3 + a] * s;
    }
    return r;
  }
};

struct CodeOf {
  const float* boxes;
  float s;
  MortonFrame frame;
  PLOC_HD uint64_t operator()(int64_t i) const {
    float c[3];
    frame_centroid(boxes, i, s, c);
    float size = 0.0f;
    if (frame.size_bits != 0) {  // box_size of the box in the normalised frame, as sequential.py
      const float* b = boxes + 6 * i;
      size = box_size(b[3] * s - b[0] * s, b[4] * s - b[1] * s, b[5] * s - b[2] * s);
    }
    return morton_code(c[0], c[1], c[2], size, frame);
  }
};

// `centroid_bounds`, when given, are the centroid bounds already reduced (native/morton30.h).
inline MortonFrame morton_frame_of(Context& ctx, const float* boxes, int64_t n, float s, const Config& config,
                                   const Bounds* centroid_bounds = nullptr) {
  const Bounds init{{INFINITY, INFINITY, INFINITY}, {-INFINITY, -INFINITY, -INFINITY}};
  const auto first = thrust::counting_iterator<int64_t>(0), last = thrust::counting_iterator<int64_t>(n);
  const Bounds b = centroid_bounds ? *centroid_bounds
                                   : thrust::transform_reduce(ctx.exec(), first, last, CentroidBounds{boxes, s}, init,
                                                              MergeBounds{});
  ctx.launched("morton_codes: centroid bounds");
  if (config.morton_extended) {
    // Min and max are exact; a zero's sign does not reach the size scale (x - (-0) == x - 0).
    const Bounds box = thrust::transform_reduce(ctx.exec(), first, last, FrameBox{boxes, s}, init, MergeBounds{});
    ctx.launched("morton_codes: scene box");
    return make_frame(b.lo, b.hi, config.morton_bits, true, box.lo, box.hi);
  }
  const MortonFrame frame = make_frame(b.lo, b.hi, config.morton_bits);
  return config.morton_axes == MortonAxes::nonflat ? without_flat_axes(frame, config.morton_bits) : frame;
}

inline void morton_codes(Context& ctx, const float* boxes, int64_t n, float s, const MortonFrame& frame,
                         uint64_t* codes) {
  thrust::transform(ctx.exec(), thrust::counting_iterator<int64_t>(0), thrust::counting_iterator<int64_t>(n), codes,
                    CodeOf{boxes, s, frame});
  ctx.launched("morton_codes: codes");
}

// order = primitive indices sorted by (code, index). `codes` is left in an unspecified state.
inline void sort_by_code(Context& ctx, uint64_t* codes, int32_t* order, int64_t n, int morton_bits) {
#if PLOC_CUDA
  DeviceArray<uint64_t> codes_out(n, ctx, "sorted Morton codes");
  DeviceArray<int32_t> index(n, ctx, "primitive indices");
  thrust::sequence(ctx.exec(), index.data(), index.data() + n);
  ctx.launched("sort: primitive indices");
  size_t bytes = 0;
  cuda_check(cub::DeviceRadixSort::SortPairs(nullptr, bytes, codes, codes_out.data(), index.data(), order,
                                             static_cast<int>(n), 0, morton_bits, ctx.stream),
             "sizing the radix sort");
  DeviceArray<unsigned char> temp(bytes, ctx, "radix sort temporary storage");
  cuda_check(cub::DeviceRadixSort::SortPairs(temp.data(), bytes, codes, codes_out.data(), index.data(), order,
                                             static_cast<int>(n), 0, morton_bits, ctx.stream),
             "sort: radix sort");
  ctx.launched("sort: radix sort");
#else
  (void)morton_bits;  // 30-bit codes take the uint32 path of native/morton30.h and radix_sort.h
  thrust::sequence(ctx.exec(), order, order + n);
  thrust::stable_sort_by_key(ctx.exec(), codes, codes + n, order);
#endif
}

PLOC_DETAIL_END
