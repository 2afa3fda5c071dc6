// Subtree collapsing (docs/design.md §1, step 5), mirrored from reference/spec/collapse.py, as data-parallel passes.
//
// The binary tree's interior nodes come in batches, one per PLOC iteration: iteration t created
// the contiguous id range [b(t+1), b(t)), and its children are leaves or come from earlier
// batches (larger ids). So a bottom-up pass is one parallel loop per batch from the first to the
// last, and a top-down pass the same loops in reverse; no node waits on another of its batch.
//
//   costs (bottom-up)  cost_leaf = (c_I·SA)·n, cost_interior = ((c_T·SA) + C(l)) + C(r),
//                      collapsible = n <= k (fixed) | cost_leaf < cost_interior (adaptive)
//   states (top-down)  a child of an interior node is a leaf if collapsible, else interior;
//                      everything below a leaf is invalid; the root is never a leaf (N > 1)
//   compaction         one exclusive scan over (valid << 32 | leaf size) gives each kept node its
//                      new id and each leaf its first primitive, in node order
//   primitives         each primitive goes to its leaf at the offset of its binary leaf in the
//                      leaf's left-to-right order (start(w) - start(leaf)).
#pragma once

#include <cstdint>
#include <vector>

#include <thrust/for_each.h>
#include <thrust/iterator/counting_iterator.h>

#include "../bvh.h"
#include "../config.h"
#include "../geometry.h"
#include "context.h"
#include "merge.h"
#include "scan.h"

PLOC_DETAIL_BEGIN

constexpr uint8_t kInvalid = 0, kInterior = 1, kLeaf = 2;  // trace.STATE_*

struct CollapseArrays {
  const float* lo;
  const float* hi;
  const int32_t* left;
  const int32_t* right;
  float s, c_t, c_i;
  int32_t max_leaf;  // 0: adaptive
  int32_t* size;
  float* cost;
  uint8_t* collapsible;
  uint8_t* state;
  int32_t* start;    // first position of the node's primitives in left-to-right order
  int32_t* leaf_of;  // for a leaf or an invalid node: the leaf above it (itself for a leaf)
  // recorded only in debug mode (null otherwise)
  float* area;
  float* cost_leaf;
  float* cost_interior;
};

PLOC_HD float frame_area(const CollapseArrays& a, int32_t v) {
  const float s = a.s;
  const int64_t b = row3(v);
  return surface_area(a.lo[b] * s, a.lo[b + 1] * s, a.lo[b + 2] * s, a.hi[b] * s, a.hi[b + 1] * s, a.hi[b + 2] * s);
}

// A primitive's leaf: always collapsible, cost_interior = inf.
struct LeafCosts {
  CollapseArrays a;
  int32_t first_leaf;
  PLOC_HD void operator()(int64_t k) const {
    const int32_t v = first_leaf + static_cast<int32_t>(k);
    const float area = frame_area(a, v);
    const float leaf = (a.c_i * area) * 1.0f;
    a.size[v] = 1;
    a.cost[v] = leaf;
    a.collapsible[v] = 1;
    if (a.area) {
      a.area[v] = area;
      a.cost_leaf[v] = leaf;
      a.cost_interior[v] = INFINITY;
    }
  }
};

struct InteriorCosts {
  CollapseArrays a;
  PLOC_HD void operator()(int64_t index) const {
    const int32_t v = static_cast<int32_t>(index);
    const int32_t l = a.left[v], r = a.right[v];
    const float area = frame_area(a, v);
    const int32_t n = a.size[l] + a.size[r];
    const float leaf = (a.c_i * area) * static_cast<float>(n);
    const float interior = ((a.c_t * area) + a.cost[l]) + a.cost[r];
    const bool collapsible = a.max_leaf > 0 ? n <= a.max_leaf : leaf < interior;
    a.size[v] = n;
    a.cost[v] = collapsible ? leaf : interior;
    a.collapsible[v] = collapsible;
    if (a.area) {
      a.area[v] = area;
      a.cost_leaf[v] = leaf;
      a.cost_interior[v] = interior;
    }
  }
};

struct RootState {
  CollapseArrays a;
  int32_t node_count;
  PLOC_HD void operator()(int64_t) const {
    a.state[0] = node_count == 1 ? kLeaf : kInterior;
    a.start[0] = 0;
    a.leaf_of[0] = 0;
  }
};

struct ChildStates {
  CollapseArrays a;
  PLOC_HD void operator()(int64_t index) const {
    const int32_t v = static_cast<int32_t>(index);
    const int32_t l = a.left[v], r = a.right[v];
    const uint8_t st = a.state[v];
    const int32_t children[2] = {l, r};
    for (int k = 0; k < 2; ++k) {
      const int32_t c = children[k];
      a.state[c] = st == kInterior ? (a.collapsible[c] ? kLeaf : kInterior) : kInvalid;
      a.leaf_of[c] = st == kInterior ? c : a.leaf_of[v];
    }
    a.start[l] = a.start[v];
    a.start[r] = a.start[v] + a.size[l];
  }
};

struct KeptAndLeafSize {
  const uint8_t* state;
  const int32_t* size;
  PLOC_HD uint64_t operator()(int64_t v) const {
    const uint64_t valid = state[v] != kInvalid;
    return (valid << 32) | (state[v] == kLeaf ? static_cast<uint64_t>(size[v]) : 0u);
  }
};

struct WriteCollapsed {
  CollapseArrays a;
  const uint64_t* scan;
  float* lo;
  float* hi;
  int32_t *left, *right, *first, *count, *new_id;
  PLOC_HD void operator()(int64_t index) const {
    const int32_t v = static_cast<int32_t>(index);
    const uint8_t st = a.state[v];
    if (new_id) new_id[v] = st == kInvalid ? -1 : static_cast<int32_t>(scan[v] >> 32);
    if (st == kInvalid) return;
    const int32_t u = static_cast<int32_t>(scan[v] >> 32);
    for (int k = 0; k < 3; ++k) {
      lo[row3(u) + k] = a.lo[row3(v) + k];
      hi[row3(u) + k] = a.hi[row3(v) + k];
    }
    if (st == kInterior) {
      left[u] = static_cast<int32_t>(scan[a.left[v]] >> 32);
      right[u] = static_cast<int32_t>(scan[a.right[v]] >> 32);
      first[u] = -1;
      count[u] = 0;
    } else {
      left[u] = -1;
      right[u] = -1;
      first[u] = static_cast<int32_t>(scan[v] & kKeptMask);
      count[u] = a.size[v];
    }
  }
};

struct PlacePrimitives {
  CollapseArrays a;
  const uint64_t* scan;
  const int32_t* order;
  int32_t first_leaf;
  int32_t* prims;
  PLOC_HD void operator()(int64_t i) const {
    const int32_t w = first_leaf + static_cast<int32_t>(i);
    const int32_t leaf = a.leaf_of[w];
    prims[static_cast<int32_t>(scan[leaf] & kKeptMask) + (a.start[w] - a.start[leaf])] = order[i];
  }
};

template <class F>
void parallel_range(Context& ctx, const char* what, int32_t begin, int32_t end, F f) {
  for_each_index(ctx, what, begin, end, f);
}

// Collapses the binary tree (device arrays) into `out`; `batch_begin` has one entry per
// iteration plus one: b(0) = N - 1, ..., b(K) = 0. Records collapse/* into `trace` when given;
// with `out` null the tree stays on the device and is dropped (the benchmark).
inline void collapse(Context& ctx, int32_t n, const NodeArrays& nodes, const int32_t* order, float s,
                     const Config& config, const std::vector<int32_t>& batch_begin, Bvh* out, Trace* trace) {
  const int32_t m = 2 * n - 1;
  DeviceArray<int32_t> size(m, ctx, "collapse: subtree sizes"), start(m, ctx, "collapse: primitive offsets"),
      leaf_of(m, ctx, "collapse: leaf of each node");
  DeviceArray<float> cost(m, ctx, "collapse: costs");
  DeviceArray<uint8_t> collapsible(m, ctx, "collapse: decisions"), state(m, ctx, "collapse: states");
  DeviceArray<float> area, cost_leaf, cost_interior;
  if (trace) {
    area = DeviceArray<float>(m, ctx, "trace: areas");
    cost_leaf = DeviceArray<float>(m, ctx, "trace: leaf costs");
    cost_interior = DeviceArray<float>(m, ctx, "trace: interior costs");
  }
  const CollapseArrays a{nodes.lo, nodes.hi, nodes.left, nodes.right, s, config.c_t, config.c_i,
                         config.leaves == Config::kAdaptive ? 0 : config.leaves, size.data(),
                         cost.data(), collapsible.data(), state.data(), start.data(), leaf_of.data(), area.data(),
                         cost_leaf.data(), cost_interior.data()};

  parallel_range(ctx, "collapse: leaf costs", 0, n, LeafCosts{a, n - 1});
  const int32_t batches = static_cast<int32_t>(batch_begin.size()) - 1;
  for (int32_t t = 0; t < batches; ++t)
    parallel_range(ctx, "collapse: interior costs", batch_begin[t + 1], batch_begin[t], InteriorCosts{a});
  parallel_range(ctx, "collapse: root state", 0, 1, RootState{a, m});
  for (int32_t t = batches - 1; t >= 0; --t)
    parallel_range(ctx, "collapse: child states", batch_begin[t + 1], batch_begin[t], ChildStates{a});

  DeviceArray<uint64_t> scan(m + 1, ctx, "collapse: compaction scan");
  const uint64_t total =
      exclusive_scan(ctx, "collapse: compaction scan", KeptAndLeafSize{state.data(), size.data()}, m, scan.data());
  const int32_t kept = static_cast<int32_t>(total >> 32);
  DeviceArray<float> lo(3 * static_cast<size_t>(kept), ctx, "BVH boxes"), hi(3 * static_cast<size_t>(kept), ctx, "BVH boxes");
  DeviceArray<int32_t> left(kept, ctx, "BVH children"), right(kept, ctx, "BVH children"),
      first(kept, ctx, "BVH leaf ranges"), count(kept, ctx, "BVH leaf ranges"), prims(n, ctx, "BVH primitives");
  DeviceArray<int32_t> new_id;
  if (trace) new_id = DeviceArray<int32_t>(m, ctx, "trace: new ids");
  parallel_range(ctx, "collapse: compaction", 0, m,
                 WriteCollapsed{a, scan.data(), lo.data(), hi.data(), left.data(), right.data(), first.data(),
                                count.data(), new_id.data()});
  parallel_range(ctx, "collapse: primitives", 0, n, PlacePrimitives{a, scan.data(), order, n - 1, prims.data()});

  if (out) {
    out->lo = lo.to_host();
    out->hi = hi.to_host();
    out->left = left.to_host();
    out->right = right.to_host();
    out->first = first.to_host();
    out->count = count.to_host();
    out->prims = prims.to_host();
  }
  if (trace) {
    trace->primitives = size.to_host();
    trace->area = area.to_host();
    trace->cost_leaf = cost_leaf.to_host();
    trace->cost_interior = cost_interior.to_host();
    trace->cost = cost.to_host();
    trace->collapsible = collapsible.to_host();
    trace->state = state.to_host();
    trace->new_id = new_id.to_host();
  }
}

PLOC_DETAIL_END
