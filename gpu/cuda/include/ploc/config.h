// Build parameters of one PLOC build (mirrors reference/config.py) and the backend's tuning policy.
//
// `Config` holds what decides the tree: every execution given the same Config returns the same
// tree, bit for bit. `Policy` holds what only decides the speed (tile and block sizes); no value
// of it may change a single bit of the result, and the tests run the native backend with several.
#pragma once

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace ploc {

enum class Ties : int32_t {
  robust = 0,  // equal distances: nearer offset first, then even i prefers i+1, odd i prefers i-1
  paper = 1,   // equal distances: the lowest slot index wins (the original code)
};

struct Config {
  int32_t radius = 14;        // search radius r: cluster i looks at clusters i-r .. i+r
  Ties ties = Ties::robust;
  // 1: the binary tree, no collapsing; k >= 2: collapse every subtree of at most k primitives;
  // kAdaptive: collapse bottom-up by SAH (c_I·SA·n < c_T·SA + C(L) + C(R)), no size cap.
  int32_t max_leaf_size = 1;
  int32_t morton_bits = 30;   // 30 (10 bits per axis) or 63 (21 bits per axis)
  float c_t = 3.0f;           // SAH cost of a traversal step (float32, as the reference rounds it)
  float c_i = 2.0f;           // SAH cost of a primitive intersection
  // Config.radius_schedule: 0 is "fixed" (every iteration searches with `radius`); w > 0 is
  // "grow" with w warm-up iterations: radius 1 for iterations 0 .. w-1, then one more per
  // iteration up to `radius` (ploc.reference.spec.config.GROW_WARMUP is 3).
  int32_t grow_warmup = 0;
  // Config.morton_extended: extended Morton codes (Vinkler et al. 2017), the box size's bits
  // inserted among the spatial ones (morton.h).
  bool morton_extended = false;
  // Config.morton_axes: false "all", true "nonflat" (flat axes left out of the codes, morton.h).
  bool morton_nonflat = false;

  static constexpr int32_t kAdaptive = 0;
  bool collapses() const { return max_leaf_size != 1; }
  // reference Config.radius_at: the search radius of iteration t (0-based).
  int32_t radius_at(int32_t t) const {
    if (grow_warmup == 0) return radius;
    const int32_t grown = t - grow_warmup + 2;
    return grown < 1 ? 1 : (grown < radius ? grown : radius);
  }
};

// Rejects a Config the reference would reject, with the reference's wording (config.py).
inline void check(const Config& c) {
  if (c.radius < 1)
    throw std::invalid_argument("radius must be an integer >= 1, got " + std::to_string(c.radius));
  if (c.ties != Ties::robust && c.ties != Ties::paper)
    throw std::invalid_argument("ties must be one of robust, paper");
  if (c.max_leaf_size < 0)
    throw std::invalid_argument("leaves must be 1, 'adaptive' or a maximum leaf size >= 1, got " +
                                std::to_string(c.max_leaf_size));
  if (c.grow_warmup < 0) throw std::invalid_argument("grow_warmup must be >= 0");
  if (c.morton_bits != 30 && c.morton_bits != 63)
    throw std::invalid_argument("morton_bits must be 30 or 63, got " + std::to_string(c.morton_bits));
  if (c.morton_nonflat && c.morton_extended)
    throw std::invalid_argument("morton_axes='nonflat' does not combine with morton_extended");
  if (!(c.c_t > 0.0f && c.c_t < INFINITY)) throw std::invalid_argument("c_t must be a positive finite number");
  if (!(c.c_i > 0.0f && c.c_i < INFINITY)) throw std::invalid_argument("c_i must be a positive finite number");
}

// Tuning knobs. Each costs or buys speed only.
struct Policy {
  // Clusters per nearest-neighbour tile (B). A tile reads B + 2r boxes and evaluates (B + r)·r
  // distances, each once for both ends of the pair; larger B amortises the 2r halo (r/B extra
  // work) but needs (B + 2r)·32 bytes of shared memory per CUDA block (or of L1 per CPU thread).
  int32_t search_tile = 256;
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
  // Native: a pass over fewer elements than this runs on the calling thread. A fork-join of the
  // OpenMP threads costs microseconds on an idle machine but a scheduler time slice (milliseconds)
  // on a loaded one, while a pass of this size takes well under a millisecond on one core.
  int64_t parallel_threshold = 32768;
  // Fail allocations beyond this many bytes of working memory (0: no cap) exactly as the device
  // failing them would: lets the tests drive the out-of-memory path, and its clean-up, anywhere.
  size_t memory_limit_bytes = 0;
};

}  // namespace ploc
