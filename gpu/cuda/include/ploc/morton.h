// Morton codes, mirrored from reference/spec/morton.py: per-axis quantisation inside the centroid
// bounds, then the bits interleaved x-first (code bit 3b+2 = bit b of qx, 3b+1 of qy, 3b of qz).
//
// Two opt-in layouts (Config), both exactly as morton.py lays them out:
// - extended codes (Vinkler et al. 2017): 9 or 19 bits per axis, and the box size
//   (dx + dy) + dz quantised into 3 or 6 bits inside the scene box's size, one size bit inserted
//   after every 6 spatial bits from the top (insert_size_bits);
// - flat axes left out ("nonflat"): the m axes whose scale is not 0 share all morton_bits
//   (morton_bits / m bits each) and are interleaved first axis first; cells may exceed 2^24, so
//   the clamp to 2^k - 1 is on integers (quantise_wide), never on float32.
#pragma once

#include <cmath>
#include <cstdint>

#include "system.h"

PLOC_NAMESPACE_BEGIN

// Per-scene numbers every execution must agree on (morton.MortonFrame), in the normalised frame.
struct MortonFrame {
  float lo[3];     // smallest centroid per axis (+0.0, never -0.0)
  float hi[3];     // largest centroid per axis
  float scale[3];  // 2^k / (hi - lo), or 0 for a flat axis or an overflowing division
  int32_t bits_per_axis;    // k: bits of each axis in the code
  float size_scale = 0.0f;  // extended codes: 2^S / size of the scene box, else 0
  int32_t size_bits = 0;    // S: 3 (30-bit) or 6 (63-bit) for extended codes, 0 for plain ones
  // The axes whose bits make the code, x first (morton.MortonFrame.axes); fewer than 3 only
  // after without_flat_axes, and then the code is interleave_axes over them.
  int32_t axis_count = 3;
  int32_t axes[3] = {0, 1, 2};
};

PLOC_NAMESPACE_END

// The code itself: internals of the build.
PLOC_DETAIL_BEGIN

// morton.SIZE_BITS and morton.bits_per_axis.
inline int size_bits_of(int morton_bits) { return morton_bits == 30 ? 3 : 6; }
inline int bits_per_axis(int morton_bits, bool extended) {
  return extended ? (morton_bits - size_bits_of(morton_bits)) / 3 : morton_bits / 3;
}

// morton.box_size: the size measure of extended codes, float32, in this order.
PLOC_HD float box_size(float dx, float dy, float dz) { return (dx + dy) + dz; }

// morton.quantisation_scale: float32 2^k / extent; 0 where the axis is flat or the quotient
// overflows (a subnormal extent), so nothing divides by zero and no cell is infinite.
inline float quantisation_scale(float extent, int k) {
  if (!(extent > 0.0f)) return 0.0f;
  const float scale = std::ldexp(1.0f, k) / extent;
  return std::isfinite(scale) ? scale : 0.0f;
}

// morton.make_frame; extended codes also need the scene box (box_lo, box_hi) for the size scale.
inline MortonFrame make_frame(const float lo[3], const float hi[3], int morton_bits, bool extended = false,
                              const float* box_lo = nullptr, const float* box_hi = nullptr) {
  MortonFrame f{};
  f.bits_per_axis = bits_per_axis(morton_bits, extended);
  for (int a = 0; a < 3; ++a) {
    // + 0.0f turns a -0.0 bound into +0.0, as make_frame does.
    f.lo[a] = lo[a] + 0.0f;
    f.hi[a] = hi[a] + 0.0f;
    f.scale[a] = quantisation_scale(f.hi[a] - f.lo[a], f.bits_per_axis);
  }
  if (extended) {
    f.size_bits = size_bits_of(morton_bits);
    const float dx = box_hi[0] - box_lo[0], dy = box_hi[1] - box_lo[1], dz = box_hi[2] - box_lo[2];
    f.size_scale = quantisation_scale(box_size(dx, dy, dz), f.size_bits);
  }
  return f;
}

// morton.without_flat_axes (with axis_bits): the axes with a non-zero scale keep their bits and
// take the flat axes' share, k = morton_bits / m each, with the scale 2^k / extent; a frame
// without a flat axis is returned as it is. No axis spreading: k = 0 and every code is 0.
inline MortonFrame without_flat_axes(const MortonFrame& frame, int morton_bits) {
  MortonFrame f = frame;
  int m = 0;
  for (int a = 0; a < 3; ++a)
    if (frame.scale[a] > 0.0f) f.axes[m++] = a;
  if (m == 3) return frame;
  f.axis_count = m;
  f.bits_per_axis = m > 0 ? morton_bits / m : 0;
  for (int a = 0; a < 3; ++a)
    f.scale[a] = frame.scale[a] > 0.0f ? quantisation_scale(frame.hi[a] - frame.lo[a], f.bits_per_axis) : 0.0f;
  return f;
}

// morton.quantise: min(floor((c - lo) · scale), 2^k - 1); c >= lo, so the cell is never negative.
PLOC_HD uint64_t quantise(float c, float lo, float scale, int k) {
  const float cell = floorf((c - lo) * scale);
  const float top = static_cast<float>((1u << k) - 1u);  // exact: 2^21 - 1 < 2^24
  return cell < top ? static_cast<uint64_t>(cell) : static_cast<uint64_t>((1u << k) - 1u);
}

// morton.spread_bits: two zero bits after each of the low 21 bits.
PLOC_HD uint64_t spread_bits(uint64_t q) {
  uint64_t x = q & 0x1FFFFFull;
  x = (x | (x << 32)) & 0x001F00000000FFFFull;
  x = (x | (x << 16)) & 0x001F0000FF0000FFull;
  x = (x | (x << 8)) & 0x100F00F00F00F00Full;
  x = (x | (x << 4)) & 0x10C30C30C30C30C3ull;
  x = (x | (x << 2)) & 0x1249249249249249ull;
  return x;
}

// morton.insert_size_bits: one bit of `size_cell` after every 6 spatial bits, from the top.
PLOC_HD uint64_t insert_size_bits(uint64_t code, uint64_t size_cell, int size_bits, int k) {
  const int low_bits = 3 * k - 6 * size_bits;
  const uint64_t high = code >> low_bits, low = code & ((1ull << low_bits) - 1ull);
  uint64_t out = 0;
  for (int g = 0; g < size_bits; ++g)  // group g from the least significant: 6 spatial bits, then a size bit
    out |= ((((high >> (6 * g)) & 63ull) << 1) | ((size_cell >> g) & 1ull)) << (7 * g);
  return (out << low_bits) | low;
}

// morton.codes_array_axes's quantisation: the cell in float32, the clamp to 2^k - 1 on integers
// (k up to 63; the cell is below 2^64, as (c - lo) <= extent and scale <= 2^k / extent).
PLOC_HD uint64_t quantise_wide(float c, float lo, float scale, int k) {
  const uint64_t cell = static_cast<uint64_t>(floorf((c - lo) * scale));
  const uint64_t top = (k >= 64 ? ~0ull : (1ull << k) - 1ull);
  return cell < top ? cell : top;
}

// morton.spread_bits_2: one zero bit after each of the low 32 bits.
PLOC_HD uint64_t spread_bits_2(uint64_t q) {
  uint64_t x = q & 0xFFFFFFFFull;
  x = (x | (x << 16)) & 0x0000FFFF0000FFFFull;
  x = (x | (x << 8)) & 0x00FF00FF00FF00FFull;
  x = (x | (x << 4)) & 0x0F0F0F0F0F0F0F0Full;
  x = (x | (x << 2)) & 0x3333333333333333ull;
  x = (x | (x << 1)) & 0x5555555555555555ull;
  return x;
}

// The code of a centroid; `size` (box_size of the box in the normalised frame) is read only by
// extended codes. Frames from without_flat_axes with fewer than 3 axes interleave those alone.
PLOC_HD uint64_t morton_code(float cx, float cy, float cz, float size, const MortonFrame& f) {
  const int k = f.bits_per_axis;
  if (f.axis_count < 3) {
    const float c[3] = {cx, cy, cz};
    if (f.axis_count == 0) return 0;
    const int a0 = f.axes[0];
    const uint64_t q0 = quantise_wide(c[a0], f.lo[a0], f.scale[a0], k);
    if (f.axis_count == 1) return q0;
    const int a1 = f.axes[1];
    return (spread_bits_2(q0) << 1) | spread_bits_2(quantise_wide(c[a1], f.lo[a1], f.scale[a1], k));
  }
  const uint64_t code = (spread_bits(quantise(cx, f.lo[0], f.scale[0], k)) << 2) |
                        (spread_bits(quantise(cy, f.lo[1], f.scale[1], k)) << 1) |
                        spread_bits(quantise(cz, f.lo[2], f.scale[2], k));
  if (f.size_bits == 0) return code;
  // morton.size_cells_array: the size quantised like an axis whose minimum is 0.
  return insert_size_bits(code, quantise(size, 0.0f, f.size_scale, f.size_bits), f.size_bits, k);
}

PLOC_DETAIL_END
