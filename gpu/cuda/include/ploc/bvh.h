// What a build returns: the canonical BVH of reference/spec/bvh.py, the binary tree it came from, and
// (in debug mode) the trace of docs/trace-format.md, array for array.
#pragma once

#include <cstdint>
#include <vector>

#include "arrays.h"
#include "morton.h"

PLOC_NAMESPACE_BEGIN

// The canonical layout: root 0, children after parents, leaves own prims[first : first + count].
struct Bvh {
  HostArray<float> lo, hi;  // (M, 3) node boxes in input coordinates
  HostArray<int32_t> left, right;  // children, -1 for a leaf
  HostArray<int32_t> first, count;  // a leaf's primitive range; -1 / 0 for interior nodes
  HostArray<int32_t> prims;  // (N,) primitive indices
  size_t node_count() const { return left.size(); }
};

// PLOC's binary tree (M = 2N - 1): interior nodes 0 .. N-2, the leaf of the i-th sorted
// primitive at N-1+i; `order` is the sort (primitive index of each leaf).
struct BinaryTree {
  HostArray<float> lo, hi;
  HostArray<int32_t> left, right;
  HostArray<int32_t> order;
  // Policy::binary_ranges: first in [0, 2N-1), count in [2N-1, 4N-2) of a larger block (empty
  // unless asked for).
  HostArray<int32_t> ranges;
};

// The recorded run (debug mode only); field names follow the trace format.
struct Trace {
  int32_t frame_exponent = 0;
  MortonFrame frame{};
  HostArray<uint64_t> codes;  // input order
  std::vector<int64_t> offsets{0};  // iteration k owns [offsets[k], offsets[k+1])
  std::vector<int32_t> clusters, nn, new_node, next_position;
  std::vector<float> distance;
  // collapse/* (only when the config collapses)
  HostArray<int32_t> primitives, new_id;
  HostArray<float> area, cost_leaf, cost_interior, cost;
  HostArray<uint8_t> collapsible, state;
};

// Milliseconds per step, named as ploc/reference/spec/steps.py names them: a field per step or
// fused pass, spelled in `visit` exactly as the Python timers are keyed ("+" joins the steps
// one pass does). Host clock between synchronised stages; inside the CUDA iteration loop, CUDA
// events around the kernels of each step (device/iterate_cuda.cuh). `total` is the whole
// build_full call, so total minus the steps is the input copy and the results' download.
struct Timings {
  double boxes = 0;               // the input in the backend's memory, checked (its magnitude: the frame)
  double morton_codes = 0;        // centroid bounds, the Morton frame and the codes
  double sort = 0;                // the sort by (code, index) and the first cluster array
  double nearest_neighbours = 0;  // every iteration's search, summed
  double mutual_merges_compaction = 0;  // every iteration's flag scan, merges and compaction, summed
  double collapse = 0;
  double total = 0;
  template <class F>
  void visit(F&& f) const {
    f("boxes", boxes);
    f("morton_codes", morton_codes);
    f("sort", sort);
    f("nearest_neighbours", nearest_neighbours);
    f("mutual_merges+compaction", mutual_merges_compaction);
    f("collapse", collapse);
    f("total", total);
  }
};

struct BuildOutput {
  BinaryTree binary;
  Bvh bvh;  // the collapsed tree; empty (node_count 0) when the config does not collapse
  bool collapsed = false;
  int32_t iterations = 0;
  int32_t frame_exponent = 0;
  Timings timings;
  size_t peak_device_bytes = 0;  // high-water mark of the build's working memory (device memory on CUDA)
  std::vector<int32_t> batch_begin;  // iteration t created the node ids [batch_begin[t+1], batch_begin[t])
};

PLOC_NAMESPACE_END
