// From a builder's binary tree to the canonical BVH (baselines/tree.py canonical_binary), then
// the spec's subtree collapse (spec/collapse.py). The canonical numbering is breadth-first, so
// every level of the tree is one contiguous id range and the nodes of one level are independent:
// both passes run level by level, each level one parallel loop, and the orders the spec fixes
// (breadth-first ids, leaf ranges in id order, compaction in id order) come from prefix sums.
#pragma once

#include <omp.h>

#include <algorithm>
#include <vector>

#include "hierarchy.h"

namespace baselines {

struct Tree {  // spec/bvh.py's canonical arrays
  Vec<float> lo, hi;  // (m, 3), input coordinates
  Vec<i32> left, right, first, count, prims;
  Vec<int64_t> levels;  // breadth-first level k is ids levels[k] .. levels[k+1]-1 (binary trees)
  int64_t nodes() const { return static_cast<int64_t>(left.size()); }
};

// Exclusive prefix sum of flag(i) over [0, n) into out (n + 1 entries), two passes over T chunks.
template <class T, class Flag>
void exclusive_scan(int64_t n, Flag flag, Vec<T>& out) {
  out.resize(n + 1);
  if (n < 65536) {
    T sum = 0;
    for (int64_t i = 0; i < n; ++i) out[i] = sum, sum += flag(i);
    out[n] = sum;
    return;
  }
  const int chunks = omp_get_max_threads();
  Vec<int64_t> partial(chunks + 1, 0);
#pragma omp parallel num_threads(chunks)
  {
    const int c = omp_get_thread_num(), t = omp_get_num_threads();
    const int64_t begin = n * c / t, end = n * (c + 1) / t;
    int64_t sum = 0;
    for (int64_t i = begin; i < end; ++i) sum += flag(i);
    partial[c + 1] = sum;
#pragma omp barrier
#pragma omp single
    for (int k = 0; k < t; ++k) partial[k + 1] += partial[k];
    sum = partial[c];
    for (int64_t i = begin; i < end; ++i) out[i] = static_cast<T>(sum), sum += flag(i);
    if (c == t - 1) out[n] = static_cast<T>(sum);
  }
}

// Breadth-first from `root`, left child before right (level by level in the order
// tree.canonical_tree concatenates them), each leaf one primitive, boxes the exact unions.
// The builders' own ids say which nodes are leaves: the leaf of sorted position k is n-1+k
// (Karras' numbering, kept by HLBVH below its cut and by ATRBVH), holding primitive order[k];
// every other id is an interior node. A level's children are written straight into the next
// level's id range, so no old-to-new id map is needed.
inline Tree canonical_binary(const Vec<i32>& left, const Vec<i32>& right,
                             const Vec<i32>& order, i32 root, const Boxes& boxes) {
  const int64_t n = boxes.n, m = 2 * n - 1;
  const auto is_leaf = [n](int64_t v) { return v >= n - 1 && v < 2 * n - 1; };
  Vec<i32> kids(2 * left.size());  // (left, right) side by side: one cache line per node
#pragma omp parallel for schedule(static) if (n > PARALLEL)
  for (int64_t v = 0; v < static_cast<int64_t>(left.size()); ++v) kids[2 * v] = left[v], kids[2 * v + 1] = right[v];
  Vec<i32> old(m);  // the builder's id of each canonical id
  Vec<int64_t> offset;
  Tree t;
  t.lo.resize(3 * m);
  t.hi.resize(3 * m);
  t.left.resize(m);
  t.right.resize(m);
  t.first.resize(m);
  t.count.resize(m);
  t.prims.resize(n);
  old[0] = root;
  t.levels = {0, 1};
  while (t.levels.back() > t.levels[t.levels.size() - 2]) {
    const int64_t begin = t.levels[t.levels.size() - 2], end = t.levels.back();
    exclusive_scan(end - begin, [&](int64_t i) { return int64_t(!is_leaf(old[begin + i])); }, offset);
#pragma omp parallel for schedule(static) if (end - begin > 4096)
    for (int64_t i = 0; i < end - begin; ++i) {
      const int64_t k = begin + i, v = old[k];
      if (is_leaf(v)) continue;
      const int64_t child = end + 2 * offset[i];
      old[child] = kids[2 * v];
      old[child + 1] = kids[2 * v + 1];
      t.left[k] = static_cast<i32>(child);
      t.right[k] = static_cast<i32>(child + 1);
    }
    t.levels.push_back(end + 2 * offset[end - begin]);
  }
  t.levels.pop_back();  // the last range was empty
  exclusive_scan(m, [&](int64_t k) { return int64_t(is_leaf(old[k])); }, offset);  // leaf ranks
#pragma omp parallel for schedule(static) if (n > PARALLEL)
  for (int64_t k = 0; k < m; ++k) {
    const int64_t v = old[k];
    if (is_leaf(v)) {
      const i32 p = order[v - (n - 1)];
      t.left[k] = t.right[k] = -1;
      t.first[k] = static_cast<i32>(offset[k]);
      t.count[k] = 1;
      t.prims[offset[k]] = p;
      for (int a = 0; a < 3; ++a) t.lo[3 * k + a] = boxes.lo(p)[a], t.hi[3 * k + a] = boxes.hi(p)[a];
    } else {
      t.first[k] = -1;
      t.count[k] = 0;
    }
  }
  for (size_t level = t.levels.size() - 1; level-- > 0;) {  // bottom-up: children lie in the level below
    const int64_t begin = t.levels[level], end = t.levels[level + 1];
#pragma omp parallel for schedule(static) if (end - begin > 4096)
    for (int64_t k = begin; k < end; ++k) {
      if (t.left[k] < 0) continue;
      const i32 l = t.left[k], r = t.right[k];
      for (int a = 0; a < 3; ++a) {
        t.lo[3 * k + a] = std::min(t.lo[3 * l + a], t.lo[3 * r + a]);
        t.hi[3 * k + a] = std::max(t.hi[3 * l + a], t.hi[3 * r + a]);
      }
    }
  }
  return t;
}

enum : unsigned char { INVALID = 0, INTERIOR = 1, LEAF = 2 };

// spec/collapse.py: max_leaf > 0 is the fixed cap k, max_leaf <= 0 adaptive (cost_leaf < cost_interior).
inline Tree collapse(const Tree& b, float scale, float c_t, float c_i, int max_leaf) {
  const int64_t m = b.nodes();
  Vec<i32> size(m), start(m, 0);
  Vec<float> cost(m);
  Vec<unsigned char> collapsible(m, 1), state(m, INVALID);
  for (size_t level = b.levels.size() - 1; level-- > 0;) {  // bottom-up
    const int64_t begin = b.levels[level], end = b.levels[level + 1];
#pragma omp parallel for schedule(static) if (end - begin > 4096)
    for (int64_t v = begin; v < end; ++v) {
      float lo[3], hi[3];
      for (int a = 0; a < 3; ++a) lo[a] = b.lo[3 * v + a] * scale, hi[a] = b.hi[3 * v + a] * scale;
      const float area = surface_area(lo, hi);
      if (b.left[v] < 0) {
        size[v] = 1;
        cost[v] = (c_i * area) * 1.0f;
        continue;
      }
      const i32 l = b.left[v], r = b.right[v];
      size[v] = size[l] + size[r];
      const float cost_leaf = (c_i * area) * static_cast<float>(size[v]);
      const float cost_interior = ((c_t * area) + cost[l]) + cost[r];
      const bool c = max_leaf > 0 ? size[v] <= max_leaf : cost_leaf < cost_interior;
      collapsible[v] = c;
      cost[v] = c ? cost_leaf : cost_interior;
    }
  }
  state[0] = m == 1 ? LEAF : INTERIOR;
  for (size_t level = 0; level + 1 < b.levels.size(); ++level) {  // top-down
    const int64_t begin = b.levels[level], end = b.levels[level + 1];
#pragma omp parallel for schedule(static) if (end - begin > 4096)
    for (int64_t v = begin; v < end; ++v) {
      if (b.left[v] < 0) continue;
      const i32 l = b.left[v], r = b.right[v];
      if (state[v] == INTERIOR) {
        state[l] = collapsible[l] ? LEAF : INTERIOR;
        state[r] = collapsible[r] ? LEAF : INTERIOR;
      }
      start[l] = start[v];
      start[r] = start[v] + size[l];
    }
  }
  Vec<i32> left_to_right(b.prims.size());
#pragma omp parallel for schedule(static) if (m > PARALLEL)
  for (int64_t v = 0; v < m; ++v)
    if (b.left[v] < 0) left_to_right[start[v]] = b.prims[b.first[v]];
  Vec<i32> new_id, first;
  exclusive_scan(m, [&](int64_t v) { return int64_t(state[v] != INVALID); }, new_id);  // compaction in id order
  exclusive_scan(m, [&](int64_t v) { return state[v] == LEAF ? int64_t(size[v]) : int64_t(0); }, first);
  const int64_t kept = new_id[m];
  Tree t;
  t.lo.resize(3 * kept);
  t.hi.resize(3 * kept);
  t.left.resize(kept);
  t.right.resize(kept);
  t.first.resize(kept);
  t.count.resize(kept);
  t.prims.resize(b.prims.size());
#pragma omp parallel for schedule(static) if (m > PARALLEL)
  for (int64_t v = 0; v < m; ++v) {
    if (state[v] == INVALID) continue;
    const i32 u = new_id[v];
    for (int a = 0; a < 3; ++a) t.lo[3 * u + a] = b.lo[3 * v + a], t.hi[3 * u + a] = b.hi[3 * v + a];
    if (state[v] == INTERIOR) {
      t.left[u] = new_id[b.left[v]];
      t.right[u] = new_id[b.right[v]];
      t.first[u] = -1;
      t.count[u] = 0;
    } else {
      t.left[u] = t.right[u] = -1;
      t.first[u] = first[v];
      t.count[u] = size[v];
      std::copy_n(&left_to_right[start[v]], size[v], &t.prims[first[v]]);
    }
  }
  return t;
}

}  // namespace baselines
