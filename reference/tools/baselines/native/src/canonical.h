// From a builder's binary tree to the canonical BVH (baselines/tree.py canonical_binary), then
// the spec's subtree collapse (spec/collapse.py, its sequential form: one loop bottom-up, one
// top-down, children after parents in the canonical numbering).
#pragma once

#include <vector>

#include "hierarchy.h"

namespace baselines {

struct Tree {  // spec/bvh.py's canonical arrays
  std::vector<float> lo, hi;  // (m, 3), input coordinates
  std::vector<i32> left, right, first, count, prims;
  int64_t nodes() const { return static_cast<int64_t>(left.size()); }
};

// Breadth-first from `root`, left child before right (a queue visits the levels in the order
// tree.canonical_tree concatenates them), each leaf one primitive, boxes the exact unions.
inline Tree canonical_binary(const std::vector<i32>& left, const std::vector<i32>& right,
                             const std::vector<i32>& leaf_prim, i32 root, const Boxes& boxes) {
  std::vector<i32> old;
  old.reserve(2 * boxes.n - 1);
  old.push_back(root);
  for (size_t k = 0; k < old.size(); ++k) {
    const i32 v = old[k];
    if (left[v] >= 0) {
      old.push_back(left[v]);
      old.push_back(right[v]);
    }
  }
  const int64_t m = static_cast<int64_t>(old.size());
  std::vector<i32> new_id(left.size(), -1);
  for (int64_t k = 0; k < m; ++k) new_id[old[k]] = static_cast<i32>(k);
  Tree t;
  t.lo.resize(3 * m);
  t.hi.resize(3 * m);
  t.left.resize(m);
  t.right.resize(m);
  t.first.resize(m);
  t.count.resize(m);
  t.prims.resize(boxes.n);
  i32 leaves = 0;
  for (int64_t k = 0; k < m; ++k) {
    const i32 v = old[k];
    if (left[v] < 0) {
      t.left[k] = t.right[k] = -1;
      t.first[k] = leaves;
      t.count[k] = 1;
      const i32 p = leaf_prim[v];
      t.prims[leaves++] = p;
      for (int a = 0; a < 3; ++a) {
        t.lo[3 * k + a] = boxes.lo(p)[a];
        t.hi[3 * k + a] = boxes.hi(p)[a];
      }
    } else {
      t.left[k] = new_id[left[v]];
      t.right[k] = new_id[right[v]];
      t.first[k] = -1;
      t.count[k] = 0;
    }
  }
  for (int64_t k = m - 1; k >= 0; --k) {  // children have larger ids than their parent
    if (t.left[k] < 0) continue;
    const i32 l = t.left[k], r = t.right[k];
    for (int a = 0; a < 3; ++a) {
      const float la = t.lo[3 * l + a], ra = t.lo[3 * r + a], lh = t.hi[3 * l + a], rh = t.hi[3 * r + a];
      t.lo[3 * k + a] = la < ra ? la : ra;
      t.hi[3 * k + a] = lh > rh ? lh : rh;
    }
  }
  return t;
}

enum : unsigned char { INVALID = 0, INTERIOR = 1, LEAF = 2 };

// spec/collapse.py: max_leaf > 0 is the fixed cap k, max_leaf <= 0 adaptive (cost_leaf < cost_interior).
inline Tree collapse(const Tree& b, float scale, float c_t, float c_i, int max_leaf) {
  const int64_t m = b.nodes();
  std::vector<int64_t> size(m), start(m, 0);
  std::vector<float> cost(m);
  std::vector<unsigned char> collapsible(m, 1), state(m, INVALID);
  for (int64_t v = m - 1; v >= 0; --v) {
    float lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      lo[a] = b.lo[3 * v + a] * scale;
      hi[a] = b.hi[3 * v + a] * scale;
    }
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
  state[0] = m == 1 ? LEAF : INTERIOR;
  for (int64_t v = 0; v < m; ++v) {
    if (b.left[v] < 0) continue;
    const i32 l = b.left[v], r = b.right[v];
    if (state[v] == INTERIOR) {
      state[l] = collapsible[l] ? LEAF : INTERIOR;
      state[r] = collapsible[r] ? LEAF : INTERIOR;
    }
    start[l] = start[v];
    start[r] = start[v] + size[l];
  }
  std::vector<i32> left_to_right(b.prims.size());
  std::vector<i32> new_id(m, -1);
  int64_t kept = 0;
  for (int64_t v = 0; v < m; ++v) {
    if (b.left[v] < 0) left_to_right[start[v]] = b.prims[b.first[v]];
    if (state[v] != INVALID) new_id[v] = static_cast<i32>(kept++);
  }
  Tree t;
  t.lo.resize(3 * kept);
  t.hi.resize(3 * kept);
  t.left.resize(kept);
  t.right.resize(kept);
  t.first.resize(kept);
  t.count.resize(kept);
  t.prims.resize(b.prims.size());
  i32 filled = 0;
  for (int64_t v = 0; v < m; ++v) {
    if (state[v] == INVALID) continue;
    const i32 u = new_id[v];
    for (int a = 0; a < 3; ++a) {
      t.lo[3 * u + a] = b.lo[3 * v + a];
      t.hi[3 * u + a] = b.hi[3 * v + a];
    }
    if (state[v] == INTERIOR) {
      t.left[u] = new_id[b.left[v]];
      t.right[u] = new_id[b.right[v]];
      t.first[u] = -1;
      t.count[u] = 0;
    } else {
      t.left[u] = t.right[u] = -1;
      t.first[u] = filled;
      t.count[u] = static_cast<i32>(size[v]);
      for (int64_t j = 0; j < size[v]; ++j) t.prims[filled++] = left_to_right[start[v] + j];
    }
  }
  return t;
}

}  // namespace baselines
