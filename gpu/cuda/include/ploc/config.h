// Build parameters of one PLOC build and the backend's tuning policy.
//
// `Config` holds what decides the tree: every execution given the same Config returns the same
// tree, bit for bit. Its fields, defaults, enum spellings and the words that refuse a bad value are
// generated from the spec's table (config_schema.h, written by `make schemas` from
// reference/spec/schema/config.py), so the Python wrapper converts one into the other field by
// field (gpu/cuda/native.py) and module.cpp binds every field from the same list. `Policy` holds
// what only decides the speed (tile and block sizes); no value of it may change a single bit of
// the result, and the tests run the native backend with several.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "config_schema.h"
#include "system.h"

PLOC_NAMESPACE_BEGIN

// The most primitives a build accepts. Node ids are int32 and a binary tree over N primitives
// has 2N - 1 nodes, so N <= 2^30 - 1 keeps every id, and every scan total packed into 32 bits
// (device/merge.h, device/collapse.h), in range; indices into the (M, 3) box arrays are formed in
// 64 bits (3·v exceeds 2^31 from about 358M primitives on).
constexpr size_t kMaxPrimitives = (size_t(1) << 30) - 1;

struct Config {
  // radius, ties, leaves (1 the binary tree; k >= 2 collapse every subtree of at most k
  // primitives; kAdaptive collapse bottom-up by SAH), morton_bits, c_t, c_i (float32, as the
  // reference rounds them), radius_schedule, morton_extended, morton_axes: config_schema.h.
  PLOC_CONFIG_MEMBERS

  static constexpr int32_t kAdaptive = kLeavesAdaptive;
  bool collapses() const { return leaves != 1; }
  // Config.radius_at: the search radius of iteration t (0-based).
  int32_t radius_at(int32_t t) const {
    if (radius_schedule == RadiusSchedule::fixed) return radius;
    const int32_t grown = t - kGrowWarmup + 2;
    return grown < 1 ? 1 : (grown < radius ? grown : radius);
  }
};

// Rejects a Config the reference would reject, with the reference's words (config_schema.h).
inline void check(const Config& c) { check_fields(c); }

// Tuning knobs. Each costs or buys speed only.
struct Policy {
  // Clusters per nearest-neighbour tile (B) of the native window search (the CUDA kernel's tile
  // is its block size). A tile reads B + 2r boxes and evaluates (B + r)·r distances, each once for
  // both ends of the pair; larger B amortises the 2r halo (r/B extra work) and the per-tile set-up,
  // and the SIMD tiles hold about (B + 2r)·(24 + 4r) bytes of a CPU thread's cache (82 KiB at
  // 1024, r = 14: L2). Measured on the AVX2 tile, one thread, every iteration of an 806k build:
  // 1024 takes 2 to 4% less time than 256 (the first iteration at 10M: 4%), 2048 1 to 2% less again.
  int32_t search_tile = 1024;
  // Use the window search (each distance once, shared by both clusters). false evaluates all 2r
  // candidates per cluster directly: twice the distance work, no tile state; the CUDA backend
  // falls back to it when B + 2r boxes do not fit in shared memory.
  bool window_search = true;
  // CUDA: PLOC iterations enqueued before the host first reads the cluster count back; later
  // batches are predicted from the observed shrink rate (device/iterate_cuda.cuh). The count
  // lives on the device, so iterations past the last one are empty launches that exit at once.
  int32_t iterations_per_sync = 4;
  // Synchronise between stages to time each (Timings). The benchmark turns it off, so a build is
  // one uninterrupted stream of work apart from the reads it needs (frame, counts).
  bool stage_timings = true;
  // Native: also return the binary layout's first/count (-1/0 at the N-1 interior nodes, i/1 at
  // leaf N-1+i; BinaryTree::ranges), written at the end of the build into a cluster array's
  // block from the block cache, which the clustering has mapped (build.inl binary_ranges), where
  // two new arrays would be 16N bytes of fresh memory, the dearest part of a cold build. The
  // Python wrapper asks once per primitive count; CUDA ignores it.
  bool binary_ranges = false;
  // Native: a pass over fewer elements than this runs on the calling thread. A fork-join of the
  // OpenMP threads costs microseconds on an idle machine but a scheduler time slice (milliseconds)
  // on a loaded one, while a pass of this size takes well under a millisecond on one core.
  int64_t parallel_threshold = 32768;
  // Fail allocations beyond this many bytes of working memory (0: no cap) exactly as the device
  // failing them would: lets the tests drive the out-of-memory path, and its clean-up, anywhere.
  size_t memory_limit_bytes = 0;
  // Debug: after every kernel launch and device pass, check for a launch error and synchronise
  // the stream, so a fault is reported by the pass that caused it ("CUDA error in <pass>: ...")
  // instead of at the next synchronisation under another pass's name. Costs a host wait per pass
  // (the build is several times slower); changes no bit. The environment variable
  // PLOC_CUDA_SYNC_CHECK=1 turns it on for every build of the process (build_full reads it).
  // The native backend has no asynchronous work and ignores it.
  bool sync_check = false;
};

PLOC_NAMESPACE_END
