// Build parameters of one PLOC build and the backend's tuning policy.
//
// `Config` holds what decides the tree: every execution given the same Config returns the same
// tree, bit for bit. It is ploc.reference.spec.config.Config field for field, with Python's
// names and enum spellings (to_string/parse below), so the Python wrapper converts one into the
// other by walking the dataclass's fields (gpu/cuda/native.py). `Policy` holds what only decides
// the speed (tile and block sizes); no value of it may change a single bit of the result, and
// the tests run the native backend with several.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "system.h"

PLOC_NAMESPACE_BEGIN

enum class Ties : int32_t {
  robust = 0,  // equal distances: nearer offset first, then even i prefers i+1, odd i prefers i-1
  paper = 1,   // equal distances: the lowest slot index wins (the original code)
};

enum class RadiusSchedule : int32_t {
  fixed = 0,  // every iteration searches with `radius`
  grow = 1,   // radius 1 for iterations 0 .. kGrowWarmup-1, then one more per iteration up to `radius`
};

enum class MortonAxes : int32_t {
  all = 0,      // every axis gets morton_bits / 3 bits
  nonflat = 1,  // axes whose centroids do not spread are left out of the codes (morton.h)
};

// ploc.reference.spec.config.GROW_WARMUP: the iterations "grow" searches with radius 1
// (tests/test_native.py holds the two equal).
constexpr int32_t kGrowWarmup = 3;

// The most primitives a build accepts. Node ids are int32 and a binary tree over N primitives
// has 2N - 1 nodes, so N <= 2^30 - 1 keeps every id, and every scan total packed into 32 bits
// (device/merge.h, device/collapse.h), in range; indices into the (M, 3) box arrays are formed in
// 64 bits (3·v exceeds 2^31 from about 358M primitives on).
constexpr size_t kMaxPrimitives = (size_t(1) << 30) - 1;

struct Config {
  int32_t radius = 14;  // search radius r: cluster i looks at clusters i-r .. i+r
  Ties ties = Ties::robust;
  // Config.leaves: 1 the binary tree, no collapsing; k >= 2 collapse every subtree of at most k
  // primitives; kAdaptive ("adaptive") collapse bottom-up by SAH (c_I·SA·n < c_T·SA + C(L) + C(R)).
  int32_t leaves = 1;
  int32_t morton_bits = 30;  // 30 (10 bits per axis) or 63 (21 bits per axis)
  float c_t = 3.0f;          // SAH cost of a traversal step (float32, as the reference rounds it)
  float c_i = 2.0f;          // SAH cost of a primitive intersection
  RadiusSchedule radius_schedule = RadiusSchedule::fixed;
  // Extended Morton codes (Vinkler et al. 2017): the box size's bits among the spatial ones (morton.h).
  bool morton_extended = false;
  MortonAxes morton_axes = MortonAxes::all;

  static constexpr int32_t kAdaptive = 0;
  bool collapses() const { return leaves != 1; }
  // Config.radius_at: the search radius of iteration t (0-based).
  int32_t radius_at(int32_t t) const {
    if (radius_schedule == RadiusSchedule::fixed) return radius;
    const int32_t grown = t - kGrowWarmup + 2;
    return grown < 1 ? 1 : (grown < radius ? grown : radius);
  }
};

// Python's spellings of the enum values (config.TIE_RULES, RADIUS_SCHEDULES, MORTON_AXES).
inline const char* to_string(Ties v) { return v == Ties::paper ? "paper" : "robust"; }
inline const char* to_string(RadiusSchedule v) { return v == RadiusSchedule::grow ? "grow" : "fixed"; }
inline const char* to_string(MortonAxes v) { return v == MortonAxes::nonflat ? "nonflat" : "all"; }
// Config.leaves as Python writes it: "adaptive" or the maximum leaf size.
inline std::string leaves_to_string(int32_t leaves) {
  return leaves == Config::kAdaptive ? "adaptive" : std::to_string(leaves);
}

// The inverse of to_string; std::invalid_argument with config.py's wording for anything else.
template <class Enum>
Enum parse(const std::string& text);
template <>
inline Ties parse<Ties>(const std::string& text) {
  if (text == "robust") return Ties::robust;
  if (text == "paper") return Ties::paper;
  throw std::invalid_argument("ties must be one of robust, paper, got '" + text + "'");
}
template <>
inline RadiusSchedule parse<RadiusSchedule>(const std::string& text) {
  if (text == "fixed") return RadiusSchedule::fixed;
  if (text == "grow") return RadiusSchedule::grow;
  throw std::invalid_argument("radius_schedule must be one of fixed, grow, got '" + text + "'");
}
template <>
inline MortonAxes parse<MortonAxes>(const std::string& text) {
  if (text == "all") return MortonAxes::all;
  if (text == "nonflat") return MortonAxes::nonflat;
  throw std::invalid_argument("morton_axes must be one of all, nonflat, got '" + text + "'");
}
// config.normalise_leaves: "adaptive" or an integer >= 1.
inline int32_t parse_leaves(const std::string& text) {
  if (text == "adaptive") return Config::kAdaptive;
  size_t used = 0;
  long value = 0;
  try {
    value = std::stol(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || value < 1 || value > INT32_MAX)
    throw std::invalid_argument("leaves must be 1, 'adaptive' or a maximum leaf size >= 1, got '" + text + "'");
  return static_cast<int32_t>(value);
}

// Rejects a Config the reference would reject, with the reference's wording (config.py).
inline void check(const Config& c) {
  if (c.radius < 1)
    throw std::invalid_argument("radius must be an integer >= 1, got " + std::to_string(c.radius));
  if (c.ties != Ties::robust && c.ties != Ties::paper)
    throw std::invalid_argument("ties must be one of robust, paper");
  if (c.leaves < 0)
    throw std::invalid_argument("leaves must be 1, 'adaptive' or a maximum leaf size >= 1, got " +
                                std::to_string(c.leaves));
  if (c.morton_bits != 30 && c.morton_bits != 63)
    throw std::invalid_argument("morton_bits must be 30 or 63, got " + std::to_string(c.morton_bits));
  if (!(c.c_t > 0.0f && c.c_t < INFINITY)) throw std::invalid_argument("c_t must be a positive finite number");
  if (!(c.c_i > 0.0f && c.c_i < INFINITY)) throw std::invalid_argument("c_i must be a positive finite number");
  if (c.radius_schedule != RadiusSchedule::fixed && c.radius_schedule != RadiusSchedule::grow)
    throw std::invalid_argument("radius_schedule must be one of fixed, grow");
  if (c.morton_axes != MortonAxes::all && c.morton_axes != MortonAxes::nonflat)
    throw std::invalid_argument("morton_axes must be one of all, nonflat");
  if (c.morton_axes == MortonAxes::nonflat && c.morton_extended)
    throw std::invalid_argument("morton_axes='nonflat' does not combine with morton_extended");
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
  // Debug: after every kernel launch and device pass, check for a launch error and synchronise
  // the stream, so a fault is reported by the pass that caused it ("CUDA error in <pass>: ...")
  // instead of at the next synchronisation under another pass's name. Costs a host wait per pass
  // (the build is several times slower); changes no bit. The environment variable
  // PLOC_CUDA_SYNC_CHECK=1 turns it on for every build of the process (build_full reads it).
  // The native backend has no asynchronous work and ignores it.
  bool sync_check = false;
};

PLOC_NAMESPACE_END
