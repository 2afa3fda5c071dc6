// HLBVH as baselines/hlbvh.py builds it: LBVH's radix tree below the cut of the top `top_bits`
// Morton bits, binned SAH (BINS bins, float32 in the normalised frame) over the clusters above it.
// The top is split node by node with an explicit stack instead of level by level: a node's split
// depends only on its own clusters, so the tree is the same.
#pragma once

#include <array>
#include <utility>
#include <vector>

#include "hierarchy.h"

namespace baselines {

constexpr int BINS = 16;

struct Clusters {
  Vec<i32> root;      // the radix-tree node of each cluster, in Morton order
  Vec<float> lo, hi, c;  // (q, 3) boxes and box centroids, normalised frame
  Vec<int64_t> n;     // primitives per cluster
};

// hlbvh.cluster_roots: the first node on each root path whose range lies in one cell.
inline Clusters cluster_roots(const Hierarchy& h, int top_bits, int code_bits) {
  const int shift = code_bits - top_bits;
  Clusters cl;
  Vec<i32> stack{0};
  while (!stack.empty()) {
    const i32 v = stack.back();
    stack.pop_back();
    if ((h.codes[h.first[v]] >> shift) == (h.codes[h.last[v]] >> shift)) {
      cl.root.push_back(v);
    } else {  // spans two cells, so it is an interior node; left first keeps Morton order
      stack.push_back(h.right[v]);
      stack.push_back(h.left[v]);
    }
  }
  const size_t q = cl.root.size();
  cl.lo.resize(3 * q);
  cl.hi.resize(3 * q);
  cl.c.resize(3 * q);
  cl.n.resize(q);
#pragma omp parallel for schedule(dynamic, 64) if (q > 4096)
  for (int64_t k = 0; k < static_cast<int64_t>(q); ++k) {
    const i32 v = cl.root[k];
    float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (i32 s = h.first[v]; s <= h.last[v]; ++s) {
      const int64_t p = h.order[s];
      for (int a = 0; a < 3; ++a) {
        const float l = h.frame(p, a), u = h.frame(p, 3 + a);
        lo[a] = l < lo[a] ? l : lo[a];
        hi[a] = u > hi[a] ? u : hi[a];
      }
    }
    for (int a = 0; a < 3; ++a) {
      cl.lo[3 * k + a] = lo[a];
      cl.hi[3 * k + a] = hi[a];
      cl.c[3 * k + a] = lo[a] * 0.5f + hi[a] * 0.5f;
    }
    cl.n[k] = h.last[v] - h.first[v] + 1;
  }
  return cl;
}

// hlbvh.binned_sah_split for one node: (axis, last left bin), axis -1 where no bin boundary
// separates the clusters; `bins` gets each member's bin on every axis.
inline std::pair<int, int> binned_split(const Clusters& cl, const Vec<i32>& members,
                                        std::vector<std::array<int, 3>>& bins) {
  float seg_lo[3] = {INFINITY, INFINITY, INFINITY}, seg_hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (i32 k : members)
    for (int a = 0; a < 3; ++a) {
      const float c = cl.c[3 * k + a];
      seg_lo[a] = c < seg_lo[a] ? c : seg_lo[a];
      seg_hi[a] = c > seg_hi[a] ? c : seg_hi[a];
    }
  float scale[3];
  for (int a = 0; a < 3; ++a) {
    const float extent = seg_hi[a] - seg_lo[a];
    const float s = extent > 0.0f ? static_cast<float>(BINS) / extent : 0.0f;
    scale[a] = std::isfinite(s) ? s : 0.0f;
  }
  bins.resize(members.size());
  for (size_t i = 0; i < members.size(); ++i)
    for (int a = 0; a < 3; ++a) {
      const int64_t b = static_cast<int64_t>(std::floor((cl.c[3 * members[i] + a] - seg_lo[a]) * scale[a]));
      bins[i][a] = static_cast<int>(b < BINS - 1 ? b : BINS - 1);
    }
  float best_cost = INFINITY;
  int best_axis = -1, best_bin = 0;
  for (int axis = 0; axis < 3; ++axis) {
    float b_lo[BINS][3], b_hi[BINS][3];
    int64_t b_n[BINS] = {0};
    for (int j = 0; j < BINS; ++j)
      for (int a = 0; a < 3; ++a) b_lo[j][a] = INFINITY, b_hi[j][a] = -INFINITY;
    for (size_t i = 0; i < members.size(); ++i) {
      const int j = bins[i][axis];
      const i32 k = members[i];
      for (int a = 0; a < 3; ++a) {
        b_lo[j][a] = cl.lo[3 * k + a] < b_lo[j][a] ? cl.lo[3 * k + a] : b_lo[j][a];
        b_hi[j][a] = cl.hi[3 * k + a] > b_hi[j][a] ? cl.hi[3 * k + a] : b_hi[j][a];
      }
      b_n[j] += cl.n[k];
    }
    float r_lo[BINS][3], r_hi[BINS][3];  // suffix unions: bins j .. BINS-1
    int64_t n_r[BINS];
    for (int j = BINS - 1; j >= 0; --j)
      for (int a = 0; a < 3; ++a) {
        const bool last = j == BINS - 1;
        r_lo[j][a] = last ? b_lo[j][a] : (b_lo[j][a] < r_lo[j + 1][a] ? b_lo[j][a] : r_lo[j + 1][a]);
        r_hi[j][a] = last ? b_hi[j][a] : (b_hi[j][a] > r_hi[j + 1][a] ? b_hi[j][a] : r_hi[j + 1][a]);
        if (a == 0) n_r[j] = b_n[j] + (last ? 0 : n_r[j + 1]);
      }
    float l_lo[3] = {INFINITY, INFINITY, INFINITY}, l_hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    int64_t n_l = 0;
    float cheapest = INFINITY;
    int cheapest_j = 0;
    for (int j = 0; j < BINS - 1; ++j) {  // the split between bins j and j+1
      for (int a = 0; a < 3; ++a) {
        l_lo[a] = b_lo[j][a] < l_lo[a] ? b_lo[j][a] : l_lo[a];
        l_hi[a] = b_hi[j][a] > l_hi[a] ? b_hi[j][a] : l_hi[a];
      }
      n_l += b_n[j];
      if (n_l <= 0 || n_r[j + 1] <= 0) continue;
      const float cost = surface_area(l_lo, l_hi) * static_cast<float>(n_l)
                         + surface_area(r_lo[j + 1], r_hi[j + 1]) * static_cast<float>(n_r[j + 1]);
      if (cost < cheapest) cheapest = cost, cheapest_j = j;  // first minimum: lowest j
    }
    if (cheapest < best_cost) best_cost = cheapest, best_axis = axis, best_bin = cheapest_j;
  }
  return {best_axis, best_bin};
}

struct HlbvhTree {
  Vec<i32> left, right;  // radix-tree ids 0 .. 2n-2, top nodes after them
  i32 root;
  int64_t clusters;
};

inline HlbvhTree hlbvh(const Hierarchy& h, int top_bits, int code_bits) {
  const Clusters cl = cluster_roots(h, top_bits, code_bits);
  const int64_t q = static_cast<int64_t>(cl.root.size());
  HlbvhTree t{h.left, h.right, 0, q};
  const auto top_node = [&](const Vec<i32>& members) -> i32 {
    if (members.size() == 1) return cl.root[members[0]];
    t.left.push_back(-1);
    t.right.push_back(-1);
    return static_cast<i32>(t.left.size() - 1);
  };
  Vec<i32> all(q);
  for (int64_t k = 0; k < q; ++k) all[k] = static_cast<i32>(k);
  t.root = top_node(all);
  if (q == 1) return t;
  std::vector<std::pair<i32, Vec<i32>>> stack;
  stack.emplace_back(t.root, std::move(all));
  std::vector<std::array<int, 3>> bins;
  while (!stack.empty()) {
    auto [node, members] = std::move(stack.back());
    stack.pop_back();
    const auto [axis, split_bin] = binned_split(cl, members, bins);
    Vec<i32> lhs, rhs;  // stable partition: both sides stay in Morton order
    const size_t half = members.size() / 2;
    for (size_t i = 0; i < members.size(); ++i) {
      const bool goes_left = axis < 0 ? i < half : bins[i][axis] <= split_bin;
      (goes_left ? lhs : rhs).push_back(members[i]);
    }
    const i32 l = top_node(lhs), r = top_node(rhs);
    t.left[node] = l;
    t.right[node] = r;
    if (rhs.size() > 1) stack.emplace_back(r, std::move(rhs));
    if (lhs.size() > 1) stack.emplace_back(l, std::move(lhs));
  }
  return t;
}

}  // namespace baselines
