// Native only: one tile of the window schedule (block/window.h) in AVX-512, 16 clusters a lane.
//
// The same keys as the portable tile (device/nearest_neighbour.h: WindowTileSearch), so the same
// neighbours, bit for bit; only the order of the minima changes, and a minimum of keys is the
// same in any order. Per tile of B clusters [s, e) with its window of boxes [w0, w1):
//
//   1. the window's boxes in the normalised frame, struct of arrays (as the portable tile);
//   2. distance rows: for 16 consecutive slots p at a time (the lanes) and o = 1 .. r, the lanes'
//      six coordinates stay in registers while the boxes at p + o are loaded, d(p, p + o) is
//      evaluated (geometry.h's union_area, operation for operation: min/max are MINPS/MAXPS,
//      which return the second operand on equal values exactly as union_lo/union_hi do; no FMA
//      under -ffp-contract=off) and stored in row o, and p's best forward candidate is kept in
//      registers: its distance bits and its offset;
//   3. backward: cluster q's candidates q - o are row o at slot q - o, one unaligned load per o;
//   4. per cluster the smaller of the forward and the backward key, decoded to nn as
//      neighbour_of does.
//
// Why (distance bits, offset) pairs order as the keys: the key is distance bits << 32 | code,
// and within one direction the code grows with o (robust: o << 1 | side, the side fixed by the
// direction and q's parity; paper forward: p + o), so the first o reaching the least distance
// wins: a strict "less" while o counts up. Paper backward codes q - o shrink with o, so there a
// later o wins a tie ("less or equal"). Distances are float32 >= +0.0, whose bit patterns order
// like their values: the comparisons are unsigned ones on the bits, exactly the key's order.
#pragma once

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

#include <algorithm>
#include <cstdint>
#include <vector>

#include "../block/window.h"
#include "../config.h"

// GCC 12's AVX-512 intrinsics start from _mm512_undefined_*(), which -Wall reports as "may be
// used uninitialized" where they are inlined (a false positive); quiet for this file alone.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

PLOC_DETAIL_BEGIN

#if !PLOC_CUDA && defined(__AVX512F__)
#define PLOC_WINDOW_AVX512 1

constexpr int32_t kLanes = 16;
constexpr int32_t kWindowPrefetch = 32;  // clusters ahead (1 KiB) of the window's load

// d(p, p + o) for 16 lanes, geometry.h's union_area operation for operation.
inline __m512 union_area_x16(__m512 alx, __m512 aly, __m512 alz, __m512 ahx, __m512 ahy, __m512 ahz, __m512 blx,
                             __m512 bly, __m512 blz, __m512 bhx, __m512 bhy, __m512 bhz) {
  const __m512 dx = _mm512_sub_ps(_mm512_max_ps(ahx, bhx), _mm512_min_ps(alx, blx));
  const __m512 dy = _mm512_sub_ps(_mm512_max_ps(ahy, bhy), _mm512_min_ps(aly, bly));
  const __m512 dz = _mm512_sub_ps(_mm512_max_ps(ahz, bhz), _mm512_min_ps(alz, blz));
  const __m512 sum = _mm512_add_ps(_mm512_add_ps(_mm512_mul_ps(dx, dy), _mm512_mul_ps(dy, dz)), _mm512_mul_ps(dz, dx));
  return _mm512_mul_ps(_mm512_set1_ps(2.0f), sum);
}

// The tile's scratch: the window's boxes (six rows) and the distance rows, reused by each
// thread from tile to tile (no allocation once grown).
struct WindowScratch {
  std::vector<float> boxes;
  std::vector<uint32_t> rows;
  std::vector<uint32_t> forward_bits, forward_offset;
};

inline void window_tile_avx512(const Cluster* clusters, float s, int32_t count, int32_t radius, int32_t tile_size,
                               Ties ties, int32_t t, int32_t* nn, float* distance) {
  const Tile w = tile_of(t, tile_size, count, radius);
  thread_local WindowScratch scratch;
  // Slots are local to the window (slot - w0); rows are padded by a lane block and the radius,
  // so every 16-wide load at p + o stays inside the arrays.
  const int32_t size = w.w1 - w.w0;
  const int32_t stride = (size + radius + 2 * kLanes + kLanes - 1) / kLanes * kLanes;
  scratch.boxes.resize(6 * static_cast<size_t>(stride));
  scratch.rows.resize(static_cast<size_t>(radius) * stride);
  scratch.forward_bits.resize(stride);
  scratch.forward_offset.resize(stride);
  float* lx = scratch.boxes.data();
  float *ly = lx + stride, *lz = ly + stride, *hx = lz + stride, *hy = hx + stride, *hz = hy + stride;
  for (int32_t k = 0; k < size; ++k) {
    // A tile's window is a short stream (B + 2r clusters of 32 bytes): asking for the clusters
    // kWindowPrefetch ahead keeps the loads ahead of the hardware prefetcher's ramp-up.
    _mm_prefetch(reinterpret_cast<const char*>(clusters + w.w0 + k + kWindowPrefetch), _MM_HINT_T0);
    scale_box_into(clusters[w.w0 + k], s, k, lx, ly, lz, hx, hy, hz);
  }
  for (int32_t k = size; k < stride; ++k) lx[k] = ly[k] = lz[k] = hx[k] = hy[k] = hz[k] = 0.0f;

  const __m512i lane = _mm512_set_epi32(15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0);
  const __m512i none = _mm512_set1_epi32(-1);
  const int32_t first = std::max(w.w0, w.s - radius) - w.w0;  // the first slot a row needs
  const int32_t tile_begin = w.s - w.w0, tile_end = w.e - w.w0;
  uint32_t* rows = scratch.rows.data();
  // 2. Distance rows, and the forward minima of the tile's own lanes.
  for (int32_t p = first; p < tile_end; p += kLanes) {
    const __m512 alx = _mm512_loadu_ps(lx + p), aly = _mm512_loadu_ps(ly + p), alz = _mm512_loadu_ps(lz + p);
    const __m512 ahx = _mm512_loadu_ps(hx + p), ahy = _mm512_loadu_ps(hy + p), ahz = _mm512_loadu_ps(hz + p);
    const __m512i slot = _mm512_add_epi32(_mm512_set1_epi32(p), lane);
    // Lanes of the tile (forward minima kept), and the last slot + 1 whose candidate exists.
    const __mmask16 mine = _mm512_cmpge_epi32_mask(slot, _mm512_set1_epi32(tile_begin)) &
                           _mm512_cmplt_epi32_mask(slot, _mm512_set1_epi32(tile_end));
    const bool interior = p + kLanes + radius <= size;
    __m512i best = none, best_o = _mm512_setzero_si512();
    for (int32_t o = 1; o <= radius; ++o) {
      const int32_t q = p + o;
      const __m512 d = union_area_x16(alx, aly, alz, ahx, ahy, ahz, _mm512_loadu_ps(lx + q), _mm512_loadu_ps(ly + q),
                                      _mm512_loadu_ps(lz + q), _mm512_loadu_ps(hx + q), _mm512_loadu_ps(hy + q),
                                      _mm512_loadu_ps(hz + q));
      const __m512i bits = _mm512_castps_si512(d);
      _mm512_storeu_si512(rows + static_cast<size_t>(o - 1) * stride + p, bits);
      // Lanes whose candidate p + o exists (all of them but near the end of the array).
      const __mmask16 exists = interior ? mine
                                        : mine & _mm512_cmplt_epi32_mask(_mm512_add_epi32(slot, _mm512_set1_epi32(o)),
                                                                         _mm512_set1_epi32(size));
      const __mmask16 better = _mm512_mask_cmplt_epu32_mask(exists, bits, best);
      best = _mm512_mask_mov_epi32(best, better, bits);
      best_o = _mm512_mask_mov_epi32(best_o, better, _mm512_set1_epi32(o));
    }
    // Only the tile's lanes are stored; the others' slots belong to a neighbouring tile.
    _mm512_mask_storeu_epi32(scratch.forward_bits.data() + p, mine, best);
    _mm512_mask_storeu_epi32(scratch.forward_offset.data() + p, mine, best_o);
  }
  // 3 and 4. Backward minima, then each cluster's key and neighbour.
  const bool paper = ties == Ties::paper;
  for (int32_t q = tile_begin; q < tile_end; q += kLanes) {
    const __m512i slot = _mm512_add_epi32(_mm512_set1_epi32(q), lane);
    const __mmask16 mine = _mm512_cmplt_epi32_mask(slot, _mm512_set1_epi32(tile_end));
    __m512i best = none, best_o = _mm512_setzero_si512();
    for (int32_t o = 1; o <= radius && o <= q - first + kLanes - 1; ++o) {
      const __mmask16 exists = mine & _mm512_cmpge_epi32_mask(slot, _mm512_set1_epi32(first + o));
      if (!exists) continue;
      const __m512i bits = _mm512_maskz_loadu_epi32(exists, rows + static_cast<size_t>(o - 1) * stride + q - o);
      const __mmask16 better = paper ? _mm512_mask_cmple_epu32_mask(exists, bits, best)
                                     : _mm512_mask_cmplt_epu32_mask(exists, bits, best);
      best = _mm512_mask_mov_epi32(best, better, bits);
      best_o = _mm512_mask_mov_epi32(best_o, better, _mm512_set1_epi32(o));
    }
    const __m512i fbits = _mm512_maskz_loadu_epi32(mine, scratch.forward_bits.data() + q);
    const __m512i fo = _mm512_maskz_loadu_epi32(mine, scratch.forward_offset.data() + q);
    // The codes of both candidates in q's key (window.h: forward_code, backward_code).
    const __m512i global = _mm512_add_epi32(slot, _mm512_set1_epi32(w.w0));
    __m512i fcode, bcode;
    if (paper) {
      fcode = _mm512_add_epi32(global, fo);
      bcode = _mm512_sub_epi32(global, best_o);
    } else {
      const __m512i parity = _mm512_and_si512(global, _mm512_set1_epi32(1));
      fcode = _mm512_or_si512(_mm512_slli_epi32(fo, 1), parity);
      bcode = _mm512_or_si512(_mm512_slli_epi32(best_o, 1), _mm512_xor_si512(parity, _mm512_set1_epi32(1)));
    }
    // Forward wins on a smaller distance, or on an equal one with the smaller code.
    const __mmask16 forward = _mm512_cmplt_epu32_mask(fbits, best) |
                              (_mm512_cmpeq_epi32_mask(fbits, best) & _mm512_cmplt_epu32_mask(fcode, bcode));
    const __m512i j = _mm512_mask_blend_epi32(forward, _mm512_sub_epi32(global, best_o), _mm512_add_epi32(global, fo));
    _mm512_mask_storeu_epi32(nn + w.w0 + q, mine, j);
    if (distance)
      _mm512_mask_storeu_ps(distance + w.w0 + q, mine, _mm512_castsi512_ps(_mm512_mask_blend_epi32(forward, best, fbits)));
  }
}
#endif

PLOC_DETAIL_END

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
