// The start every baseline shares with the numpy ones (baselines/hierarchy.py, lbvh.py): the
// normalised frame, PLOC's Morton codes, the (code, index) sort and Karras' radix tree with the
// sorted range of every node. Float32 exactly as the spec writes it (geometry.py, morton.py): one
// evaluation order per formula, no FMA contraction (the CMake flags), so the codes and therefore
// the trees are the numpy baselines' bit for bit.
#pragma once

#include <chrono>
#include <cmath>
#include <string>
#include <utility>
#include <cstdint>
#include <algorithm>
#include <cstring>
#include <vector>

#include "memory.h"

namespace baselines {

using i32 = int32_t;
using u64 = uint64_t;

// Loops over fewer elements run on one thread: waking a second one costs more than they do.
constexpr int64_t PARALLEL = 16384;

struct Boxes {  // (n, 2, 3) float32, C order: box k is lo = p[6k .. 6k+3), hi = p[6k+3 .. 6k+6)
  const float* p;
  int64_t n;
  const float* lo(int64_t k) const { return p + 6 * k; }
  const float* hi(int64_t k) const { return p + 6 * k + 3; }
};

inline float surface_area(const float* lo, const float* hi) {
  const float dx = hi[0] - lo[0], dy = hi[1] - lo[1], dz = hi[2] - lo[2];
  return 2.0f * ((dx * dy + dy * dz) + dz * dx);
}

// geometry.frame_exponent / frame_scale: E with max |coordinate| * 2^-E in [0.5, 1), clamped.
inline int frame_exponent(const Boxes& b) {
  float largest = 0.0f;
#pragma omp parallel for reduction(max : largest) if (b.n > PARALLEL)
  for (int64_t k = 0; k < 6 * b.n; ++k) largest = std::fmax(largest, std::fabs(b.p[k]));
  if (largest == 0.0f) return 0;
  int e = 0;
  std::frexp(largest, &e);
  return e < -126 ? -126 : (e > 126 ? 126 : e);
}

struct Hierarchy {
  int64_t n = 0;
  int exponent = 0;
  float scale = 1.0f;
  const float* input = nullptr;  // (n, 2, 3) boxes, input order; times `scale`: the normalised frame
  float frame(int64_t k, int j) const { return input[6 * k + j] * scale; }  // j: lo x,y,z then hi x,y,z
  Vec<u64> codes;     // Morton codes in sorted order
  Vec<i32> order;     // primitive at each sorted position
  Vec<i32> left, right, first, last;  // Karras ids: interior i, leaf of position k at n-1+k
};

inline u64 spread3(u64 q) {  // morton.spread_bits: two zero bits after each of the low 21 bits
  u64 x = q & 0x1FFFFFull;
  x = (x | (x << 32)) & 0x1F00000000FFFFull;
  x = (x | (x << 16)) & 0x1F0000FF0000FFull;
  x = (x | (x << 8)) & 0x100F00F00F00F00Full;
  x = (x | (x << 4)) & 0x10C30C30C30C30C3ull;
  x = (x | (x << 2)) & 0x1249249249249249ull;
  return x;
}

// morton.quantisation_scale: 2^k / extent, 0 for a flat axis or when the division overflows.
inline float quantisation_scale(float extent, int k) {
  if (!(extent > 0.0f)) return 0.0f;
  const float s = std::ldexp(1.0f, k) / extent;
  return std::isfinite(s) ? s : 0.0f;
}

// Step 2 of the spec with Config.morton_axes = "all" and plain (not extended) codes.
inline void morton_codes(const float* input, float s, int64_t n, int morton_bits, Vec<u64>& codes) {
  const int k = morton_bits / 3;
  Vec<float> c(3 * n);
  float cmin[3] = {INFINITY, INFINITY, INFINITY}, cmax[3] = {-INFINITY, -INFINITY, -INFINITY};
#pragma omp parallel if (n > PARALLEL)
  {
    float lmin[3] = {INFINITY, INFINITY, INFINITY}, lmax[3] = {-INFINITY, -INFINITY, -INFINITY};
#pragma omp for nowait
    for (int64_t i = 0; i < n; ++i)
      for (int a = 0; a < 3; ++a) {
        const float v = (input[6 * i + a] * s) * 0.5f + (input[6 * i + 3 + a] * s) * 0.5f;
        c[3 * i + a] = v;
        lmin[a] = v < lmin[a] ? v : lmin[a];
        lmax[a] = v > lmax[a] ? v : lmax[a];
      }
#pragma omp critical
    for (int a = 0; a < 3; ++a) {
      cmin[a] = lmin[a] < cmin[a] ? lmin[a] : cmin[a];
      cmax[a] = lmax[a] > cmax[a] ? lmax[a] : cmax[a];
    }
  }
  float lo[3], scale[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = cmin[a] + 0.0f;  // -0.0 becomes +0.0, as make_frame does
    scale[a] = quantisation_scale((cmax[a] + 0.0f) - lo[a], k);
  }
  const float top = static_cast<float>((1u << k) - 1u);
  codes.resize(n);
#pragma omp parallel for if (n > PARALLEL)
  for (int64_t i = 0; i < n; ++i) {
    u64 q[3];
    for (int a = 0; a < 3; ++a) {
      const float cell = std::floor((c[3 * i + a] - lo[a]) * scale[a]);
      q[a] = static_cast<u64>(cell < top ? cell : top);
    }
    codes[i] = (spread3(q[0]) << 2) | (spread3(q[1]) << 1) | spread3(q[2]);
  }
}

// Stable LSD radix sort by code from index order: the spec's (code, index) key.
inline void sort_by_code(const Vec<u64>& codes, int bits, Vec<i32>& order, Vec<u64>& sorted) {
  const int64_t n = static_cast<int64_t>(codes.size());
  Vec<u64> key(codes), key_tmp(n);
  Vec<i32> idx(n), idx_tmp(n);
  for (int64_t i = 0; i < n; ++i) idx[i] = static_cast<i32>(i);
  constexpr int DIGIT = 11;
  constexpr u64 MASK = (1u << DIGIT) - 1;
  Vec<int64_t> count(MASK + 2);
  for (int shift = 0; shift < bits; shift += DIGIT) {
    std::fill(count.begin(), count.end(), 0);
    for (int64_t i = 0; i < n; ++i) ++count[((key[i] >> shift) & MASK) + 1];
    for (u64 d = 0; d <= MASK; ++d) count[d + 1] += count[d];
    for (int64_t i = 0; i < n; ++i) {
      const int64_t at = count[(key[i] >> shift) & MASK]++;
      key_tmp[at] = key[i];
      idx_tmp[at] = idx[i];
    }
    key.swap(key_tmp);
    idx.swap(idx_tmp);
  }
  order.swap(idx);
  sorted.swap(key);
}

inline int bit_length(u64 x) { return x ? 64 - __builtin_clzll(x) : 0; }

// lbvh.common_prefix: leading bits shared by the keys (code, position); -1 outside [0, n).
inline int delta(const u64* codes, int64_t n, int64_t i, int64_t j) {
  if (j < 0 || j >= n) return -1;
  const u64 differ = codes[i] ^ codes[j];
  return differ ? 64 - bit_length(differ) : 96 - bit_length(static_cast<u64>(i ^ j));
}

// Karras' Algorithm 4 (lbvh.radix_tree), one interior node per iteration, and each node's range.
inline void radix_tree(Hierarchy& h) {
  const int64_t n = h.n, m = 2 * n - 1;
  h.left.assign(m, -1);
  h.right.assign(m, -1);
  h.first.resize(m);
  h.last.resize(m);
  const u64* codes = h.codes.data();
#pragma omp parallel for schedule(static) if (n > PARALLEL)
  for (int64_t k = 0; k < n; ++k) h.first[n - 1 + k] = h.last[n - 1 + k] = static_cast<i32>(k);
#pragma omp parallel for schedule(static) if (n > PARALLEL)
  for (int64_t i = 0; i < n - 1; ++i) {
    const int64_t d = delta(codes, n, i, i + 1) > delta(codes, n, i, i - 1) ? 1 : -1;
    const int delta_min = delta(codes, n, i, i - d);
    int64_t l_max = 2;
    while (delta(codes, n, i, i + l_max * d) > delta_min) l_max *= 2;
    int64_t length = 0;
    for (int64_t step = l_max / 2; step > 0; step /= 2)
      if (delta(codes, n, i, i + (length + step) * d) > delta_min) length += step;
    const int64_t j = i + length * d;
    const int delta_node = delta(codes, n, i, j);
    int64_t split = 0, divisor = 2;
    bool done = length <= 0;
    while (!done) {
      const int64_t step = (length + divisor - 1) / divisor;
      if (delta(codes, n, i, i + (split + step) * d) > delta_node) split += step;
      done = step <= 1;
      divisor *= 2;
    }
    const int64_t gamma = i + split * d + (d < 0 ? d : 0);
    const int64_t lo = i < j ? i : j, hi = i < j ? j : i;
    h.left[i] = static_cast<i32>(lo == gamma ? n - 1 + gamma : gamma);
    h.right[i] = static_cast<i32>(hi == gamma + 1 ? n - 1 + gamma + 1 : gamma + 1);
    h.first[i] = static_cast<i32>(lo);
    h.last[i] = static_cast<i32>(hi);
  }
}

// hierarchy.radix_hierarchy: frame, codes, sort, tree (n >= 2).
using Stages = std::vector<std::pair<std::string, double>>;

inline Hierarchy radix_hierarchy(const Boxes& b, int morton_bits, Stages& stages) {
  auto mark = std::chrono::steady_clock::now();
  const auto lap = [&](const char* stage) {
    const auto now = std::chrono::steady_clock::now();
    stages.emplace_back(stage, std::chrono::duration<double>(now - mark).count());
    mark = now;
  };
  Hierarchy h;
  h.n = b.n;
  h.exponent = frame_exponent(b);
  h.scale = std::ldexp(1.0f, -h.exponent);
  h.input = b.p;
  Vec<u64> codes;
  lap("frame");
  morton_codes(h.input, h.scale, b.n, morton_bits, codes);
  lap("morton codes");
  sort_by_code(codes, morton_bits, h.order, h.codes);
  lap("sort");
  radix_tree(h);
  lap("radix tree");
  return h;
}

}  // namespace baselines
