// ATRBVH as baselines/atrbvh.py builds it: LBVH, then `passes` bottom-up passes of agglomerative
// treelet restructuring (treelets of t leaves, float32 in the normalised frame). The numpy code
// runs the nodes of one height in lock-step; their subtrees are disjoint and a treelet lies in
// its root's subtree, so here they run as one parallel loop per height, each node on its own.
#pragma once

#include <algorithm>
#include <vector>

#include "hierarchy.h"

namespace baselines {

struct AtrbvhTree {
  Vec<i32> left, right;  // radix-tree ids, restructured
  int64_t restructured = 0;
};

// One treelet: form it (largest-area leaf expanded first), cluster its leaves greedily, keep the
// new topology if its SAH cost is lower. Reads and writes nodes of v's subtree only.
inline bool restructure(i32 v, int t, Vec<i32>& left, Vec<i32>& right, Vec<float>& lo,
                        Vec<float>& hi, Vec<float>& area, Vec<float>& cost, float c_t) {
  // Scratch reused across calls on each thread (one treelet per call, millions of calls).
  thread_local Vec<i32> leaves, internal, s_node, new_left, new_right;
  thread_local Vec<float> s_lo, s_hi, s_cost, d, new_lo, new_hi, new_cost;
  thread_local Vec<unsigned char> active;
  leaves.resize(t), internal.resize(t - 1);
  leaves[0] = left[v];
  leaves[1] = right[v];
  internal[0] = v;
  for (int count = 2; count < t; ++count) {
    int j = -1;
    for (int s = 0; s < count; ++s)  // the first slot of largest area among the interior ones
      if (left[leaves[s]] >= 0 && (j < 0 || area[leaves[s]] > area[leaves[j]])) j = s;
    const i32 x = leaves[j];
    leaves[j] = left[x];
    leaves[count] = right[x];
    internal[count - 1] = x;
  }
  // agglomerate.py: the closest pair (a < b) by SA of the union, ties lowest a then lowest b.
  s_lo.resize(3 * t), s_hi.resize(3 * t), s_cost.resize(t), s_node.assign(leaves.begin(), leaves.end());
  d.assign(t * t, INFINITY);
  active.assign(t, 1);
  for (int s = 0; s < t; ++s) {
    for (int a = 0; a < 3; ++a) s_lo[3 * s + a] = lo[3 * leaves[s] + a], s_hi[3 * s + a] = hi[3 * leaves[s] + a];
    s_cost[s] = cost[leaves[s]];
  }
  const auto union_area = [&](int a, int b) {
    float ulo[3], uhi[3];
    for (int k = 0; k < 3; ++k) {
      ulo[k] = std::min(s_lo[3 * a + k], s_lo[3 * b + k]);
      uhi[k] = std::max(s_hi[3 * a + k], s_hi[3 * b + k]);
    }
    return surface_area(ulo, uhi);
  };
  for (int a = 0; a < t; ++a)
    for (int b = a + 1; b < t; ++b) d[a * t + b] = union_area(a, b);
  new_left.resize(t - 1), new_right.resize(t - 1), new_cost.resize(t - 1);
  new_lo.resize(3 * (t - 1)), new_hi.resize(3 * (t - 1));
  for (int step = 0; step < t - 1; ++step) {
    int best = 0;
    for (int k = 1; k < t * t; ++k)
      if (d[k] < d[best]) best = k;
    const int a = best / t, b = best % t;
    for (int k = 0; k < 3; ++k) {
      s_lo[3 * a + k] = std::min(s_lo[3 * a + k], s_lo[3 * b + k]);
      s_hi[3 * a + k] = std::max(s_hi[3 * a + k], s_hi[3 * b + k]);
    }
    active[b] = 0;
    for (int x = 0; x < t; ++x) d[b * t + x] = d[x * t + b] = INFINITY;
    for (int x = 0; x < t; ++x) {
      if (x == a) continue;
      const float dx = active[x] ? union_area(a, x) : INFINITY;
      if (x > a) d[a * t + x] = dx; else d[x * t + a] = dx;
    }
    const int slot = t - 2 - step;
    new_left[slot] = s_node[a];
    new_right[slot] = s_node[b];
    for (int k = 0; k < 3; ++k) new_lo[3 * slot + k] = s_lo[3 * a + k], new_hi[3 * slot + k] = s_hi[3 * a + k];
    const float merged = (c_t * surface_area(&s_lo[3 * a], &s_hi[3 * a]) + s_cost[a]) + s_cost[b];
    new_cost[slot] = merged;
    s_node[a] = internal[slot];
    s_cost[a] = merged;
  }
  if (!(new_cost[0] < cost[v])) return false;
  for (int slot = 0; slot < t - 1; ++slot) {
    const i32 id = internal[slot];
    left[id] = new_left[slot];
    right[id] = new_right[slot];
    for (int k = 0; k < 3; ++k) lo[3 * id + k] = new_lo[3 * slot + k], hi[3 * id + k] = new_hi[3 * slot + k];
    area[id] = surface_area(&lo[3 * id], &hi[3 * id]);
    cost[id] = new_cost[slot];
  }
  return true;
}

inline AtrbvhTree atrbvh(const Hierarchy& h, int t, int passes, float c_t, float c_i) {
  const int64_t n = h.n, m = 2 * n - 1;
  AtrbvhTree out{h.left, h.right, 0};
  Vec<i32>& left = out.left;
  Vec<i32>& right = out.right;
  Vec<float> lo(3 * m), hi(3 * m), area(m), cost(m);
  for (int64_t k = 0; k < n; ++k)
    for (int a = 0; a < 3; ++a) {
      lo[3 * (n - 1 + k) + a] = h.frame(h.order[k], a);
      hi[3 * (n - 1 + k) + a] = h.frame(h.order[k], 3 + a);
    }
  Vec<i32> bfs;
  const auto breadth_first = [&] {
    bfs.assign(1, 0);
    for (size_t k = 0; k < bfs.size(); ++k)
      if (left[bfs[k]] >= 0) bfs.push_back(left[bfs[k]]), bfs.push_back(right[bfs[k]]);
  };
  breadth_first();
  for (int64_t k = m - 1; k >= 0; --k) {
    const i32 v = bfs[k];
    if (left[v] < 0) continue;
    for (int a = 0; a < 3; ++a) {
      lo[3 * v + a] = std::min(lo[3 * left[v] + a], lo[3 * right[v] + a]);
      hi[3 * v + a] = std::max(hi[3 * left[v] + a], hi[3 * right[v] + a]);
    }
  }
#pragma omp parallel for if (m > PARALLEL)
  for (int64_t v = 0; v < m; ++v) area[v] = surface_area(&lo[3 * v], &hi[3 * v]);
  Vec<int64_t> size(m);
  Vec<int> height(m);
  Vec<i32> schedule(n - 1);
  for (int pass = 0; pass < passes; ++pass) {
#pragma omp parallel for if (n > PARALLEL)
    for (int64_t k = n - 1; k < m; ++k) cost[k] = c_i * area[k];
    breadth_first();
    for (int64_t k = m - 1; k >= 0; --k) {
      const i32 v = bfs[k];
      if (left[v] < 0) {
        size[v] = 1, height[v] = 0;
      } else {
        size[v] = size[left[v]] + size[right[v]];
        height[v] = 1 + std::max(height[left[v]], height[right[v]]);
      }
    }
    // hierarchy.height_order: by height, then id; a node comes after every node below it.
    for (int64_t i = 0; i < n - 1; ++i) schedule[i] = static_cast<i32>(i);
    std::stable_sort(schedule.begin(), schedule.end(), [&](i32 a, i32 b) { return height[a] < height[b]; });
    int64_t restructured = 0;
    for (size_t begin = 0; begin < schedule.size();) {
      size_t end = begin;
      while (end < schedule.size() && height[schedule[end]] == height[schedule[begin]]) ++end;
#pragma omp parallel for schedule(dynamic, 256) reduction(+ : restructured) if (end - begin > 256)
      for (int64_t g = static_cast<int64_t>(begin); g < static_cast<int64_t>(end); ++g) {
        const i32 v = schedule[g];
        cost[v] = (c_t * area[v] + cost[left[v]]) + cost[right[v]];
        if (size[v] >= t && restructure(v, t, left, right, lo, hi, area, cost, c_t)) ++restructured;
      }
      begin = end;
    }
    out.restructured += restructured;
  }
  return out;
}

}  // namespace baselines
