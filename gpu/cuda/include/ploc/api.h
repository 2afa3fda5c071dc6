// The C++ API: PLOC without Python. Link `ploc_native` (any CPU, Thrust on OpenMP) or `ploc_cuda`
// (an NVIDIA GPU); both implement these functions from the same source and return the same
// trees, bit for bit, as the Python reference (reference/spec/sequential.py).
//
//     std::vector<float> boxes = ...;              // N boxes: lo.xyz, hi.xyz, float32
//     ploc::Bvh bvh = ploc::build(boxes.data(), boxes.size() / 6, ploc::Config{});
//
// Input must be finite with lo <= hi and no -0.0 (reference/spec/scene.py); `build` checks
// it and throws std::invalid_argument naming the first bad primitive.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "bvh.h"
#include "config.h"

PLOC_NAMESPACE_BEGIN

// Called after each PLOC iteration (native) or each batch of iterations (CUDA) with the number
// of clusters left; an exception thrown from it aborts the build cleanly.
using Progress = std::function<void(int64_t clusters)>;

// The canonical BVH of `n` boxes (the binary tree, or the collapsed one when the config says so).
Bvh build(const float* boxes, size_t n, const Config& config);

// Everything a build knows: both trees, counts, timings, and the trace when `trace` is given
// (debug mode). Without `trace` nothing is recorded and nothing is paid for recording.
BuildOutput build_full(const float* boxes, size_t n, const Config& config, const Policy& policy = {},
                       Trace* trace = nullptr, const Progress& progress = {});

// The binary tree in canonical form (first/count/prims of its leaves), e.g. for build_full's
// output when the config does not collapse.
Bvh canonical(const BinaryTree& binary);

// Closest-hit traversal of a canonical BVH over triangles (N, 3, 3), watertight ray/triangle
// test (Woop, Benthin, Wald 2013). Per ray: t (inf on a miss), the primitive (-1 on a miss),
// nodes visited and triangles tested. `nodes` views a Bvh's arrays (from any source).
struct BvhView {
  const float* lo;
  const float* hi;
  const int32_t* left;
  const int32_t* right;
  const int32_t* first;
  const int32_t* count;
  const int32_t* prims;
  size_t node_count;
  size_t prim_count;
};
struct Hits {
  HostArray<float> t;
  HostArray<int32_t> prim, node_visits, prim_tests;
};
Hits trace_rays(const BvhView& bvh, const float* triangles, size_t triangle_count, const float* origins,
                const float* directions, size_t ray_count, float t_max);

// Takes back the memory of an array a build's output released (HostArray::release) once its
// user is done with it; std::free is as correct. Native: the block joins the working-memory
// cache, so the next build of the same size writes its outputs into pages already mapped (no
// first-touch faults). CUDA: std::free. The Python module's numpy arrays end here.
void give_back_host_memory(void* p, size_t bytes) noexcept;

// Starts what every build needs once per process, so that a first build does not pay for it:
// native, the OpenMP worker threads; CUDA, nothing (the device context is made by the first
// build, which is also where a machine without a device says so). The Python module calls it
// when it is imported; builds work without it.
void warm_up();

// Which backend this library is ("native" or "cuda"), and whether it can run here: an empty
// string when it can, else why not (e.g. "no CUDA device: ...").
const char* backend_name();
std::string unavailable_reason();

// Bytes of working memory this thread's builds hold right now: 0 between builds, also after a
// build that threw (every buffer is RAII-owned).
size_t working_memory_bytes();

// CUDA: device-side timing of `repeats` builds of boxes already uploaded once, the tree left on
// the device (no download), and the peak device memory of one build. Native: host clock.
struct BenchResult {
  std::vector<double> milliseconds;
  size_t peak_device_bytes = 0;  // input boxes included
  int32_t iterations = 0;
  std::vector<int32_t> batch_begin;  // as BuildOutput::batch_begin (cluster counts per iteration)
};
BenchResult bench(const float* boxes, size_t n, const Config& config, int repeats, const Policy& policy = {});

// Native only (reference/cli/programs/window_bound.py): the window search's tile on one thread,
// as the build runs it, over the first `clusters` clusters of the first iteration (the sorted
// leaves of `boxes`), timed `repeats` times; the neighbours it found (the build's own for every
// cluster whose window lies inside the first `clusters`) and which tile ran (avx512, avx2 or
// portable). The radius is config.radius, clamped to clusters - 1; the tile size is the
// policy's search_tile.
struct WindowBenchResult {
  std::vector<double> milliseconds;
  std::vector<int32_t> nn;
  int32_t radius = 0;
  const char* tile = "";
};
WindowBenchResult window_bench(const float* boxes, size_t n, const Config& config, int32_t clusters, int repeats,
                               const Policy& policy = {});

// Native only: this core's clock (a chain of dependent adds) and how many 8-float vector
// instructions it retires a cycle over independent chains (0 without AVX2): of one kind, and of
// two kinds in turn (max then add, max then multiply), which show whether the kinds share pipes.
struct VectorPipes {
  double clock_ghz = 0, max_per_cycle = 0, add_per_cycle = 0, mul_per_cycle = 0;
  double max_add_per_cycle = 0, max_mul_per_cycle = 0;
};
VectorPipes vector_pipes();

// CUDA: the device's name, compute capability, memory and peak bandwidth (for GB/s reports).
std::string device_description();
double device_bandwidth_gbs();

PLOC_NAMESPACE_END
