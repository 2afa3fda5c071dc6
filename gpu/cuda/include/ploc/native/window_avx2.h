// Native only: one tile of the window schedule (block/window.h) in AVX2, 8 clusters a lane block,
// for CPUs without AVX-512 (native/window_avx512.h is the 16-lane twin).
//
// The same keys as the portable tile (device/nearest_neighbour.h: WindowTileSearch), so the same
// neighbours, bit for bit; only the order of the minima changes, and a minimum of keys is the
// same in any order. Per tile of B clusters [s, e) with its window of boxes [w0, w1):
//
//   1. the window's boxes in the normalised frame, struct of arrays, 8 clusters at a time as the
//      sweep first needs them: two 4x4 transposes of the clusters' lo and hi halves, then the
//      scale (c.lo[k] * s, as the portable tile's prologue);
//   2. one sweep over the window in blocks of 8 slots p (the lanes), aligned to the tile's start:
//      for o = 1 .. r the lanes' boxes stay in registers while the boxes at p + o are loaded, the
//      half area of the union is evaluated (geometry.h's union_area before its final 2·: MINPS /
//      MAXPS return the second operand on equal values exactly as union_lo / union_hi do; no FMA
//      under -ffp-contract=off), stored in row o, and p's best forward candidate is kept in
//      registers: its bits and its offset;
//   3. in the same loop over o, one block behind, the backward minima of block b = p - 8: cluster
//      q's candidates q - o are row o at slot q - o, written by block b or before it, one
//      unaligned load per o (the integer work of the minima overlaps the float work of the areas);
//   4. per cluster of block b the smaller of the forward and the backward key, decoded to nn as
//      neighbour_of does; the distance is 2· the half area, as union_area computes it.
//
// Why half areas order as the distances: the input check refuses infinities, NaNs and -0.0
// (native/input_check.h) and the frame scales every coordinate below 4 in magnitude, so every
// extent is a finite float in [+0, 8), every half area a finite float in [+0, 192), and d = 2·h
// is exact (doubling changes only the exponent): h and d have the same order and the same ties,
// and the winner's 2·h is the portable tile's d, bit for bit.
//
// Why signed compares order them as the key's unsigned ones: the bits of a float in [+0, 192)
// lie in [0, 0x43400000), where signed and unsigned order agree, and a NaN (whose sign bit may be
// set) cannot arise from finite extents. "No candidate" (p + o past the array's end, q - o before
// its start) is kNone = 0x7FFFFFFF, above every half area; its lanes lose to every candidate.
//
// Why (bits, offset) pairs order as the keys: the key is distance bits << 32 | code, and within
// one direction the code grows with o (robust: o << 1 | side, the side fixed by the direction and
// q's parity; paper forward: p + o), so the first o reaching the least distance wins: a strict
// "less" while o counts up. Paper backward codes q - o shrink with o, so there the largest o wins a
// tie: "less or equal" while o counts up.
//
// Lanes outside the tile compute rows for the backward minima; their own results are not stored.
#pragma once

#if defined(__AVX2__)
#include <immintrin.h>
#endif

#include <algorithm>
#include <cstdint>
#include <initializer_list>
#include <type_traits>
#include <vector>

#include "../block/window.h"
#include "../config.h"

PLOC_DETAIL_BEGIN

#if !PLOC_CUDA && defined(__AVX2__) && !defined(__AVX512F__)
#define PLOC_WINDOW_AVX2 1

namespace avx2 {

constexpr int32_t kLanes = 8;
constexpr int32_t kPrefetch = 64;  // clusters (2 KiB) ahead of the window's load

// Half of geometry.h's union_area (the sum before 2·) of the lanes' boxes a and the boxes at b.
inline __m256 half_union_area_x8(__m256 alx, __m256 aly, __m256 alz, __m256 ahx, __m256 ahy, __m256 ahz,
                                 const float* blx, const float* bly, const float* blz, const float* bhx,
                                 const float* bhy, const float* bhz) {
  const __m256 dx = _mm256_sub_ps(_mm256_max_ps(ahx, _mm256_loadu_ps(bhx)), _mm256_min_ps(alx, _mm256_loadu_ps(blx)));
  const __m256 dy = _mm256_sub_ps(_mm256_max_ps(ahy, _mm256_loadu_ps(bhy)), _mm256_min_ps(aly, _mm256_loadu_ps(bly)));
  const __m256 dz = _mm256_sub_ps(_mm256_max_ps(ahz, _mm256_loadu_ps(bhz)), _mm256_min_ps(alz, _mm256_loadu_ps(blz)));
  return _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(dx, dy), _mm256_mul_ps(dy, dz)), _mm256_mul_ps(dz, dx));
}

// "No candidate": above the bits of every half area (see the head comment).
constexpr int32_t kNone = 0x7FFFFFFF;

// The running minimum of one direction: a candidate replaces the best only when strictly less.
struct Best {
  __m256i bits = _mm256_set1_epi32(kNone), offset = _mm256_setzero_si256();

  void offer(__m256i candidate, __m256i o) {
    const __m256i less = _mm256_cmpgt_epi32(bits, candidate);
    bits = _mm256_min_epi32(bits, candidate);
    offset = _mm256_blendv_epi8(offset, o, less);
  }
  // Or equal: a later candidate wins a tie.
  void offer_or_equal(__m256i candidate, __m256i o) {
    const __m256i greater = _mm256_cmpgt_epi32(candidate, bits);
    bits = _mm256_min_epi32(bits, candidate);
    offset = _mm256_blendv_epi8(o, offset, greater);
  }
};

// Clusters c[0 .. 8) scaled into the struct-of-arrays rows at k: per half (lo, hi) the four
// floats of clusters i and i + 4 share a register, so one 4x4 transpose per 128-bit lane yields
// x, y and z of all eight in slot order.
inline void scale_clusters_x8(const Cluster* c, __m256 s, float* lx, float* ly, float* lz, float* hx, float* hy,
                              float* hz, int32_t k) {
  const float* f = c[0].lo;
  for (int half = 0; half < 2; ++half) {
    __m256 a[4];
    for (int i = 0; i < 4; ++i)
      a[i] = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_load_ps(f + 8 * i + 4 * half)),
                                  _mm_load_ps(f + 8 * (i + 4) + 4 * half), 1);
    const __m256 t0 = _mm256_unpacklo_ps(a[0], a[1]), t1 = _mm256_unpackhi_ps(a[0], a[1]);  // x0 x1 y0 y1, z0 z1 . .
    const __m256 t2 = _mm256_unpacklo_ps(a[2], a[3]), t3 = _mm256_unpackhi_ps(a[2], a[3]);  // x2 x3 y2 y3, z2 z3 . .
    const __m256 x = _mm256_mul_ps(_mm256_shuffle_ps(t0, t2, _MM_SHUFFLE(1, 0, 1, 0)), s);
    const __m256 y = _mm256_mul_ps(_mm256_shuffle_ps(t0, t2, _MM_SHUFFLE(3, 2, 3, 2)), s);
    const __m256 z = _mm256_mul_ps(_mm256_shuffle_ps(t1, t3, _MM_SHUFFLE(1, 0, 1, 0)), s);
    _mm256_storeu_ps((half ? hx : lx) + k, x);
    _mm256_storeu_ps((half ? hy : ly) + k, y);
    _mm256_storeu_ps((half ? hz : lz) + k, z);
  }
}

// The tile's scratch, reused by each thread from tile to tile (no allocation once grown): the
// window's boxes (six rows) and the distance rows, each `stride` long with `pad` slots before
// slot 0.
struct Scratch {
  std::vector<float> boxes;
  std::vector<uint32_t> rows;
};

}  // namespace avx2

inline void window_tile_avx2(const Cluster* clusters, float s, int32_t count, int32_t radius, int32_t tile_size,
                             Ties ties, int32_t t, int32_t* nn, float* distance) {
  using namespace avx2;
  const Tile w = tile_of(t, tile_size, count, radius);
  thread_local Scratch scratch;
  // Slots are local to the window (slot - w0). The blocks of the sweep start at `start`, the
  // tile's first slot less a whole number of blocks covering the r slots before it, so up to 7
  // slots before slot 0; backward loads reach r slots before the tile and forward loads a block
  // and r slots past the window: `pad` and `stride` keep every load inside the arrays.
  const int32_t size = w.w1 - w.w0, tile_begin = w.s - w.w0, tile_end = w.e - w.w0;
  const int32_t start = tile_begin - (tile_begin + kLanes - 1) / kLanes * kLanes;
  const int32_t pad = (radius + 2 * kLanes - 1) / kLanes * kLanes;
  const int32_t stride = pad + (size + radius + 2 * kLanes - 1) / kLanes * kLanes;
  scratch.boxes.resize(6 * static_cast<size_t>(stride));
  scratch.rows.resize(static_cast<size_t>(radius) * stride);
  float* lx = scratch.boxes.data() + pad;
  float *ly = lx + stride, *lz = ly + stride, *hx = lz + stride, *hy = hx + stride, *hz = hy + stride;
  uint32_t* rows = scratch.rows.data() + pad;

  // 1. The window's boxes, each block of 8 as the sweep first needs it (so the clusters' loads
  // overlap the distances of the blocks before); the slots around them hold zeros (their
  // distances are never offered).
  for (float* row : {lx, ly, lz, hx, hy, hz}) {
    std::fill(row - pad, row, 0.0f);
    std::fill(row + size, row - pad + stride, 0.0f);
  }
  const __m256 scale = _mm256_set1_ps(s);
  const Cluster* window = clusters + w.w0;
  int32_t ready = 0;  // the boxes of slots [0, ready) are in lx .. hz
  const auto load_until = [&](int32_t end) {
    end = std::min((end + kLanes - 1) / kLanes * kLanes, size);
    for (; ready + kLanes <= end; ready += kLanes) {
      for (int32_t line = 0; line < kLanes; line += 2)  // two clusters a cache line
        _mm_prefetch(reinterpret_cast<const char*>(window + ready + kPrefetch + line), _MM_HINT_T0);
      scale_clusters_x8(window + ready, scale, lx, ly, lz, hx, hy, hz, ready);
    }
    if (end == size)
      for (; ready < size; ++ready) scale_box_into(window[ready], s, ready, lx, ly, lz, hx, hy, hz);
  };

  const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  const bool paper = ties == Ties::paper;
  // One pass over o = 1 .. r: block p's rows and forward minima (when `forward_on`), and the
  // backward minima of block b = p - 8, whose rows are all written by now (when `backward_on`);
  // `edge` checks that each candidate exists.
  const auto sweep = [&](auto forward_on, auto backward_on, auto edge, int32_t p, Best& forward, Best& backward) {
    const __m256 alx = _mm256_loadu_ps(lx + p), aly = _mm256_loadu_ps(ly + p), alz = _mm256_loadu_ps(lz + p);
    const __m256 ahx = _mm256_loadu_ps(hx + p), ahy = _mm256_loadu_ps(hy + p), ahz = _mm256_loadu_ps(hz + p);
    const int32_t b = p - kLanes;
    const __m256i slot = _mm256_add_epi32(_mm256_set1_epi32(p), lane), end = _mm256_set1_epi32(size - 1);
    __m256i o_lanes = _mm256_setzero_si256();
    for (int32_t o = 1; o <= radius; ++o) {
      o_lanes = _mm256_add_epi32(o_lanes, _mm256_set1_epi32(1));
      uint32_t* row = rows + static_cast<size_t>(o - 1) * stride;
      if constexpr (decltype(forward_on)::value) {
        const int32_t q = p + o;
        __m256i h = _mm256_castps_si256(
            half_union_area_x8(alx, aly, alz, ahx, ahy, ahz, lx + q, ly + q, lz + q, hx + q, hy + q, hz + q));
        _mm256_storeu_si256(reinterpret_cast<__m256i*>(row + p), h);
        // Past the array's end (slot + o >= size) there is no candidate.
        if constexpr (decltype(edge)::value)
          h = _mm256_max_epi32(h, _mm256_srli_epi32(_mm256_cmpgt_epi32(_mm256_add_epi32(slot, o_lanes), end), 1));
        forward.offer(h, o_lanes);
      }
      if constexpr (decltype(backward_on)::value) {
        __m256i h = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(row + b - o));
        // Before slot 0 (b + lane < o) there is no candidate.
        if constexpr (decltype(edge)::value)
          h = _mm256_max_epi32(
              h, _mm256_srli_epi32(_mm256_cmpgt_epi32(o_lanes, _mm256_sub_epi32(slot, _mm256_set1_epi32(kLanes))), 1));
        if (paper)
          backward.offer_or_equal(h, o_lanes);
        else
          backward.offer(h, o_lanes);
      }
    }
  };
  using Yes = std::true_type;
  using No = std::false_type;

  Best previous;  // block b's forward minima, from the step before
  for (int32_t p = start; p < tile_end + kLanes; p += kLanes) {
    const int32_t b = p - kLanes;
    if (p < tile_end) load_until(p + kLanes + radius);
    // Every candidate exists unless block p reaches the array's end or block b its start.
    const bool edge = p + kLanes + radius > size || b < radius;
    Best forward, backward;
    if (b < tile_begin) {  // the rows of the slots before the tile, for its backward minima
      edge ? sweep(Yes(), No(), Yes(), p, forward, backward) : sweep(Yes(), No(), No(), p, forward, backward);
      previous = forward;
      continue;
    }
    if (p < tile_end)
      edge ? sweep(Yes(), Yes(), Yes(), p, forward, backward) : sweep(Yes(), Yes(), No(), p, forward, backward);
    else
      edge ? sweep(No(), Yes(), Yes(), p, forward, backward) : sweep(No(), Yes(), No(), p, forward, backward);

    // 4. Block b's keys: the codes of both candidates (window.h: forward_code, backward_code;
    // below 2^31, so signed compares order them too); the backward one wins on a smaller distance
    // or on an equal one with the smaller code.
    const __m256i global = _mm256_add_epi32(_mm256_set1_epi32(w.w0 + b), lane);
    __m256i fcode, bcode;
    if (paper) {
      fcode = _mm256_add_epi32(global, previous.offset);
      bcode = _mm256_sub_epi32(global, backward.offset);
    } else {
      const __m256i parity = _mm256_and_si256(global, _mm256_set1_epi32(1));
      fcode = _mm256_or_si256(_mm256_slli_epi32(previous.offset, 1), parity);
      bcode = _mm256_or_si256(_mm256_slli_epi32(backward.offset, 1), _mm256_xor_si256(parity, _mm256_set1_epi32(1)));
    }
    const __m256i back = _mm256_or_si256(
        _mm256_cmpgt_epi32(previous.bits, backward.bits),
        _mm256_and_si256(_mm256_cmpeq_epi32(backward.bits, previous.bits), _mm256_cmpgt_epi32(fcode, bcode)));
    const __m256i j = _mm256_blendv_epi8(_mm256_add_epi32(global, previous.offset),
                                         _mm256_sub_epi32(global, backward.offset), back);
    const __m256 d = _mm256_mul_ps(_mm256_set1_ps(2.0f),
                                   _mm256_castsi256_ps(_mm256_blendv_epi8(previous.bits, backward.bits, back)));
    if (b + kLanes <= tile_end) {
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(nn + w.w0 + b), j);
      if (distance) _mm256_storeu_ps(distance + w.w0 + b, d);
    } else {  // the tile's last block: only its own lanes
      const __m256i mine = _mm256_cmpgt_epi32(_mm256_set1_epi32(tile_end), _mm256_add_epi32(_mm256_set1_epi32(b), lane));
      _mm256_maskstore_epi32(nn + w.w0 + b, mine, j);
      if (distance) _mm256_maskstore_ps(distance + w.w0 + b, mine, d);
    }
    previous = forward;
  }
}
#endif

PLOC_DETAIL_END
