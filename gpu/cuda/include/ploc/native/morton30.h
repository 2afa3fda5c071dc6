// Native only: step 2 for 30-bit codes in AVX-512 (16 boxes a vector) or AVX2 (8): the centroid
// bounds and the codes, written as uint32 (a 30-bit code fits; the sort then moves half the bytes).
//
// Mirrors device/morton_codes.h operation for operation: the centroid lo·s·0.5 + hi·s·0.5
// (geometry.h centroid of the scaled box, frame_centroid), the bounds by min and max (exact, so
// the lanes' order does not matter; make_frame's + 0.0 removes a zero's sign), and for the plain
// layout (three axes, no size bits: morton.h's morton_code with k = 10) the cell
// floor((c - lo)·scale) clamped to 1023 in float32 (quantise) and the bits spread with 32-bit
// masks (spread_bits' low 10 bits). Other layouts (extended codes, flat axes left out) take
// morton_code itself per box, as do AVX2's boxes past the last whole vector of a chunk. AVX-512 brings
// the six coordinates of 16 boxes in by gathers (stride 6), AVX2 those of 8 by loads and shuffles.
#pragma once

#if defined(__AVX512F__) || defined(__AVX2__)
#include <immintrin.h>
#endif

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "../device/context.h"
#include "../device/morton_codes.h"

// GCC 12's AVX-512 intrinsics start from _mm512_undefined_*(), which -Wall reports as "may be
// used uninitialized" where they are inlined (a false positive); quiet for this file alone.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

PLOC_DETAIL_BEGIN

#if !PLOC_CUDA
constexpr int64_t kMortonChunk = 16384;  // boxes per task

#if defined(__AVX512F__)

// The scaled centroids of boxes [i, i + 16) (lanes past `valid` are box i's copies).
inline void centroids_x16(const float* boxes, int64_t i, int64_t valid, float s, __m512 c[3]) {
  const __m512i lane = _mm512_set_epi32(15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0);
  const __mmask16 live = valid >= 16 ? __mmask16(0xFFFF) : __mmask16((1u << valid) - 1u);
  const __m512i at = _mm512_maskz_mullo_epi32(live, lane, _mm512_set1_epi32(6));
  const float* b = boxes + 6 * i;
  const __m512 scale = _mm512_set1_ps(s), half = _mm512_set1_ps(0.5f);
  for (int a = 0; a < 3; ++a) {
    const __m512 lo = _mm512_mul_ps(_mm512_i32gather_ps(at, b + a, 4), scale);
    const __m512 hi = _mm512_mul_ps(_mm512_i32gather_ps(at, b + 3 + a, 4), scale);
    c[a] = _mm512_add_ps(_mm512_mul_ps(lo, half), _mm512_mul_ps(hi, half));
  }
}

inline Bounds centroid_bounds_30(Context& ctx, const float* boxes, int64_t n, float s) {
  const int64_t chunks = (n + kMortonChunk - 1) / kMortonChunk;
  std::vector<Bounds> partial(static_cast<size_t>(chunks));
  for_each_index(
      ctx, "morton_codes: centroid bounds", 0, chunks,
      [&](int64_t k) {
        const int64_t begin = k * kMortonChunk, end = std::min(n, begin + kMortonChunk);
        __m512 lo[3], hi[3];
        for (int a = 0; a < 3; ++a) {
          lo[a] = _mm512_set1_ps(INFINITY);
          hi[a] = _mm512_set1_ps(-INFINITY);
        }
        for (int64_t i = begin; i < end; i += 16) {
          __m512 c[3];
          centroids_x16(boxes, i, end - i, s, c);
          for (int a = 0; a < 3; ++a) {
            lo[a] = _mm512_min_ps(lo[a], c[a]);
            hi[a] = _mm512_max_ps(hi[a], c[a]);
          }
        }
        Bounds& r = partial[static_cast<size_t>(k)];
        alignas(64) float l[16], h[16];
        for (int a = 0; a < 3; ++a) {
          _mm512_store_ps(l, lo[a]);
          _mm512_store_ps(h, hi[a]);
          r.lo[a] = l[0];
          r.hi[a] = h[0];
          for (int j = 1; j < 16; ++j) {
            r.lo[a] = l[j] < r.lo[a] ? l[j] : r.lo[a];
            r.hi[a] = h[j] > r.hi[a] ? h[j] : r.hi[a];
          }
        }
      },
      1, n);
  Bounds b = partial[0];
  for (const Bounds& r : partial) b = MergeBounds{}(b, r);
  return b;
}

// spread_bits for 10-bit cells: two zero bits after each bit, in 32 bits.
inline __m512i spread10_x16(__m512i x) {
  x = _mm512_and_si512(_mm512_or_si512(x, _mm512_slli_epi32(x, 16)), _mm512_set1_epi32(0x030000FF));
  x = _mm512_and_si512(_mm512_or_si512(x, _mm512_slli_epi32(x, 8)), _mm512_set1_epi32(0x0300F00F));
  x = _mm512_and_si512(_mm512_or_si512(x, _mm512_slli_epi32(x, 4)), _mm512_set1_epi32(0x030C30C3));
  x = _mm512_and_si512(_mm512_or_si512(x, _mm512_slli_epi32(x, 2)), _mm512_set1_epi32(0x09249249));
  return x;
}

// morton.h quantise with k = 10: min(floor((c - lo)·scale), 1023), the clamp in float32.
inline __m512i quantise10_x16(__m512 c, float lo, float scale) {
  const __m512 cell = _mm512_roundscale_ps(_mm512_mul_ps(_mm512_sub_ps(c, _mm512_set1_ps(lo)), _mm512_set1_ps(scale)),
                                           _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC);
  const __m512 top = _mm512_set1_ps(1023.0f);
  const __mmask16 below = _mm512_cmp_ps_mask(cell, top, _CMP_LT_OQ);
  return _mm512_mask_blend_epi32(below, _mm512_set1_epi32(1023), _mm512_cvttps_epu32(cell));
}

inline void morton_codes_30(Context& ctx, const float* boxes, int64_t n, float s, const MortonFrame& frame,
                            uint32_t* codes) {
  const bool plain = frame.size_bits == 0 && frame.axis_count == 3 && frame.bits_per_axis == 10;
  const int64_t chunks = (n + kMortonChunk - 1) / kMortonChunk;
  for_each_index(
      ctx, "morton_codes: codes", 0, chunks,
      [&](int64_t k) {
        const int64_t begin = k * kMortonChunk, end = std::min(n, begin + kMortonChunk);
        if (!plain) {
          const CodeOf code{boxes, s, frame};
          for (int64_t i = begin; i < end; ++i) codes[i] = static_cast<uint32_t>(code(i));
          return;
        }
        for (int64_t i = begin; i < end; i += 16) {
          __m512 c[3];
          centroids_x16(boxes, i, end - i, s, c);
          const __m512i x = spread10_x16(quantise10_x16(c[0], frame.lo[0], frame.scale[0]));
          const __m512i y = spread10_x16(quantise10_x16(c[1], frame.lo[1], frame.scale[1]));
          const __m512i z = spread10_x16(quantise10_x16(c[2], frame.lo[2], frame.scale[2]));
          const __m512i code = _mm512_or_si512(_mm512_or_si512(_mm512_slli_epi32(x, 2), _mm512_slli_epi32(y, 1)), z);
          const int64_t valid = end - i;
          _mm512_mask_storeu_epi32(codes + i, valid >= 16 ? __mmask16(0xFFFF) : __mmask16((1u << valid) - 1u), code);
        }
      },
      1, n);
}
#elif defined(__AVX2__)
// AVX2, 8 boxes a vector: the same operations as the AVX-512 path above, the boxes' coordinates
// brought into per-axis lanes by 128-bit loads and shuffles instead of gathers (slow on AMD).

// The six coordinates of boxes [i, i + 8) per axis, lane k = box i + k. Each 128-bit half takes
// four boxes (floats 4j..4j+3 of the four in m[j]: low half boxes 0-3, high half boxes 4-7);
// two rounds of shuffles then pick each coordinate of the four.
inline void boxes_x8(const float* b, __m256 lo[3], __m256 hi[3]) {
  __m256 m[6];
  for (int j = 0; j < 6; ++j)
    m[j] = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(b + 4 * j)), _mm_loadu_ps(b + 24 + 4 * j), 1);
  const __m256 lxy01 = _mm256_shuffle_ps(m[0], m[1], _MM_SHUFFLE(3, 2, 1, 0));  // lx0 ly0 lx1 ly1
  const __m256 lxy23 = _mm256_shuffle_ps(m[3], m[4], _MM_SHUFFLE(3, 2, 1, 0));
  const __m256 lzhx01 = _mm256_shuffle_ps(m[0], m[2], _MM_SHUFFLE(1, 0, 3, 2));  // lz0 hx0 lz1 hx1
  const __m256 lzhx23 = _mm256_shuffle_ps(m[3], m[5], _MM_SHUFFLE(1, 0, 3, 2));
  const __m256 hyz01 = _mm256_shuffle_ps(m[1], m[2], _MM_SHUFFLE(3, 2, 1, 0));  // hy0 hz0 hy1 hz1
  const __m256 hyz23 = _mm256_shuffle_ps(m[4], m[5], _MM_SHUFFLE(3, 2, 1, 0));
  lo[0] = _mm256_shuffle_ps(lxy01, lxy23, _MM_SHUFFLE(2, 0, 2, 0));
  lo[1] = _mm256_shuffle_ps(lxy01, lxy23, _MM_SHUFFLE(3, 1, 3, 1));
  lo[2] = _mm256_shuffle_ps(lzhx01, lzhx23, _MM_SHUFFLE(2, 0, 2, 0));
  hi[0] = _mm256_shuffle_ps(lzhx01, lzhx23, _MM_SHUFFLE(3, 1, 3, 1));
  hi[1] = _mm256_shuffle_ps(hyz01, hyz23, _MM_SHUFFLE(2, 0, 2, 0));
  hi[2] = _mm256_shuffle_ps(hyz01, hyz23, _MM_SHUFFLE(3, 1, 3, 1));
}

// frame_centroid of boxes [i, i + 8): (lo·s)·0.5 + (hi·s)·0.5 per axis.
inline void centroids_x8(const float* boxes, int64_t i, float s, __m256 c[3]) {
  __m256 lo[3], hi[3];
  boxes_x8(boxes + 6 * i, lo, hi);
  const __m256 scale = _mm256_set1_ps(s), half = _mm256_set1_ps(0.5f);
  for (int a = 0; a < 3; ++a)
    c[a] = _mm256_add_ps(_mm256_mul_ps(_mm256_mul_ps(lo[a], scale), half),
                         _mm256_mul_ps(_mm256_mul_ps(hi[a], scale), half));
}

inline Bounds centroid_bounds_30(Context& ctx, const float* boxes, int64_t n, float s) {
  const int64_t chunks = (n + kMortonChunk - 1) / kMortonChunk;
  std::vector<Bounds> partial(static_cast<size_t>(chunks));
  for_each_index(
      ctx, "morton_codes: centroid bounds", 0, chunks,
      [&](int64_t k) {
        const int64_t begin = k * kMortonChunk, end = std::min(n, begin + kMortonChunk);
        __m256 lo[3], hi[3];
        for (int a = 0; a < 3; ++a) {
          lo[a] = _mm256_set1_ps(INFINITY);
          hi[a] = _mm256_set1_ps(-INFINITY);
        }
        int64_t i = begin;
        for (; i + 8 <= end; i += 8) {
          __m256 c[3];
          centroids_x8(boxes, i, s, c);
          for (int a = 0; a < 3; ++a) {
            lo[a] = _mm256_min_ps(lo[a], c[a]);
            hi[a] = _mm256_max_ps(hi[a], c[a]);
          }
        }
        Bounds r{{INFINITY, INFINITY, INFINITY}, {-INFINITY, -INFINITY, -INFINITY}};
        alignas(32) float l[8], h[8];
        for (int a = 0; a < 3; ++a) {
          _mm256_store_ps(l, lo[a]);
          _mm256_store_ps(h, hi[a]);
          for (int j = 0; j < 8; ++j) {
            r.lo[a] = l[j] < r.lo[a] ? l[j] : r.lo[a];
            r.hi[a] = h[j] > r.hi[a] ? h[j] : r.hi[a];
          }
        }
        for (; i < end; ++i) r = MergeBounds{}(r, CentroidBounds{boxes, s}(i));
        partial[static_cast<size_t>(k)] = r;
      },
      1, n);
  Bounds b = partial[0];
  for (const Bounds& r : partial) b = MergeBounds{}(b, r);
  return b;
}

// spread_bits for 10-bit cells: two zero bits after each bit, in 32 bits.
inline __m256i spread10_x8(__m256i x) {
  x = _mm256_and_si256(_mm256_or_si256(x, _mm256_slli_epi32(x, 16)), _mm256_set1_epi32(0x030000FF));
  x = _mm256_and_si256(_mm256_or_si256(x, _mm256_slli_epi32(x, 8)), _mm256_set1_epi32(0x0300F00F));
  x = _mm256_and_si256(_mm256_or_si256(x, _mm256_slli_epi32(x, 4)), _mm256_set1_epi32(0x030C30C3));
  x = _mm256_and_si256(_mm256_or_si256(x, _mm256_slli_epi32(x, 2)), _mm256_set1_epi32(0x09249249));
  return x;
}

// morton.h quantise with k = 10: min(floor((c - lo)·scale), 1023), the clamp in float32.
inline __m256i quantise10_x8(__m256 c, float lo, float scale) {
  const __m256 cell = _mm256_floor_ps(_mm256_mul_ps(_mm256_sub_ps(c, _mm256_set1_ps(lo)), _mm256_set1_ps(scale)));
  const __m256 below = _mm256_cmp_ps(cell, _mm256_set1_ps(1023.0f), _CMP_LT_OQ);
  return _mm256_castps_si256(_mm256_blendv_ps(_mm256_castsi256_ps(_mm256_set1_epi32(1023)),
                                              _mm256_castsi256_ps(_mm256_cvttps_epi32(cell)), below));
}

inline void morton_codes_30(Context& ctx, const float* boxes, int64_t n, float s, const MortonFrame& frame,
                            uint32_t* codes) {
  const bool plain = frame.size_bits == 0 && frame.axis_count == 3 && frame.bits_per_axis == 10;
  const int64_t chunks = (n + kMortonChunk - 1) / kMortonChunk;
  for_each_index(
      ctx, "morton_codes: codes", 0, chunks,
      [&](int64_t k) {
        const int64_t begin = k * kMortonChunk, end = std::min(n, begin + kMortonChunk);
        const CodeOf code{boxes, s, frame};
        int64_t i = begin;
        for (; plain && i + 8 <= end; i += 8) {
          __m256 c[3];
          centroids_x8(boxes, i, s, c);
          const __m256i x = spread10_x8(quantise10_x8(c[0], frame.lo[0], frame.scale[0]));
          const __m256i y = spread10_x8(quantise10_x8(c[1], frame.lo[1], frame.scale[1]));
          const __m256i z = spread10_x8(quantise10_x8(c[2], frame.lo[2], frame.scale[2]));
          const __m256i xyz = _mm256_or_si256(_mm256_or_si256(_mm256_slli_epi32(x, 2), _mm256_slli_epi32(y, 1)), z);
          _mm256_storeu_si256(reinterpret_cast<__m256i*>(codes + i), xyz);
        }
        for (; i < end; ++i) codes[i] = static_cast<uint32_t>(code(i));
      },
      1, n);
}
#else  // neither AVX-512 nor AVX2: the portable functors, codes narrowed to uint32

inline Bounds centroid_bounds_30(Context& ctx, const float* boxes, int64_t n, float s) {
  const Bounds init{{INFINITY, INFINITY, INFINITY}, {-INFINITY, -INFINITY, -INFINITY}};
  return thrust::transform_reduce(ctx.exec(), thrust::counting_iterator<int64_t>(0),
                                  thrust::counting_iterator<int64_t>(n), CentroidBounds{boxes, s}, init, MergeBounds{});
}

inline void morton_codes_30(Context& ctx, const float* boxes, int64_t n, float s, const MortonFrame& frame,
                            uint32_t* codes) {
  const CodeOf code{boxes, s, frame};
  for_each_index(ctx, "morton_codes: codes", 0, n, [&](int64_t i) { codes[i] = static_cast<uint32_t>(code(i)); });
}
#endif
#endif

PLOC_DETAIL_END

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
