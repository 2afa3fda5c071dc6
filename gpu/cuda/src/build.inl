// The PLOC pipeline, written once and compiled twice: by g++ with Thrust's OpenMP system into the
// native backend (build_native.cpp), and by nvcc into the CUDA backend (build_cuda.cu). The
// steps are the reference's (reference/spec/sequential.py); each lives in include/ploc/device/.
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <string>

#include <thrust/iterator/counting_iterator.h>
#include <thrust/reduce.h>
#include <thrust/transform_reduce.h>

#include "ploc/api.h"
#include "ploc/device/clustering.h"
#include "ploc/device/collapse.h"
#include "ploc/device/context.h"
#include "ploc/device/morton_codes.h"
// The passes only one backend has: CUDA's device-side iteration loop; the native AVX-512 input
// check and 30-bit Morton codes (each backend's check_boxes gives the same summary).
#if PLOC_CUDA
#include "ploc/device/input_check.h"
#include "ploc/device/iterate_cuda.cuh"
#else
#include "ploc/native/input_check.h"
#include "ploc/native/morton30.h"
#endif

PLOC_NAMESPACE_BEGIN
using namespace detail;  // the passes (include/ploc/device, block, native)
namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

std::string describe_bad_primitive(const float* b, int64_t i) {
  static const char* axes = "xyz";
  std::ostringstream m;
  m << "primitive " << i << ", ";
  for (int k = 0; k < 6; ++k)
    if (!std::isfinite(b[k])) {
      m << (k < 3 ? "lo" : "hi") << ", " << axes[k % 3] << " is " << b[k];
      return m.str();
    }
  for (int k = 0; k < 6; ++k)
    if (b[k] == 0.0f && std::signbit(b[k])) {
      m << (k < 3 ? "lo" : "hi") << "." << axes[k % 3] << " is -0.0 (canonical boxes have no negative zeros)";
      return m.str();
    }
  for (int k = 0; k < 3; ++k)
    if (b[k] > b[3 + k]) {
      m << "lo." << axes[k] << " = " << b[k] << " > hi." << axes[k] << " = " << b[3 + k];
      return m.str();
    }
  return m.str();
}

Context& context() { return Context::for_this_thread(); }

#if !PLOC_CUDA
// Policy::binary_ranges. The block has a cluster array's size so that the block cache hands back
// one the clustering has mapped (its first iteration writes at least N/2 clusters of 32 bytes, so
// the first 16N bytes); without the cache it is fresh.
HostArray<int32_t> binary_ranges(Context& ctx, int32_t n) {
  const int64_t m = 2 * static_cast<int64_t>(n) - 1;
  HostArray<Cluster> block = DeviceArray<Cluster>(n, ctx, "binary leaf ranges").to_host();
  const size_t ints = block.size() * (sizeof(Cluster) / sizeof(int32_t));  // 8N >= 4N - 2
  HostArray<int32_t> ranges(reinterpret_cast<int32_t*>(block.release()), ints);
  int32_t* const first = ranges.data();
  int32_t* const count = first + m;
  for_each_index(ctx, "binary leaf ranges", 0, m, [=](int64_t v) {
    const bool leaf = v >= n - 1;
    first[v] = leaf ? static_cast<int32_t>(v - (n - 1)) : -1;
    count[v] = leaf ? 1 : 0;
  });
  return ranges;
}
#endif

// The whole build from boxes already in the backend's memory; the trees end on the host unless
// `keep_on_device`, which the benchmark uses to time the device work alone.
// With Policy::stage_timings each step's time goes to out->timings under its steps.py name.
void run(Context& ctx, const float* boxes, int32_t n, float largest, const Config& config, const Policy& policy,
         Trace* trace, const Progress& progress, BuildOutput* out, bool download_trees = true) {
  const int32_t m = 2 * n - 1;
  auto stage = [&](const char* what) {
    if (policy.stage_timings) ctx.synchronize(what);
    return Clock::now();
  };
  const auto elapsed = [](Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double, std::milli>(b - a).count();
  };
  Timings* timings = policy.stage_timings ? &out->timings : nullptr;
  auto t0 = Clock::now();
  const int32_t exponent = frame_exponent(largest);
  const float s = frame_scale(exponent);
  DeviceArray<int32_t> order(n, ctx, "sorted primitive order");
  Clock::time_point t1;
#if !PLOC_CUDA
  if (config.morton_bits == 30) {  // uint32 codes, the 3-pass radix sort (native/morton30.h, radix_sort.h)
    const Bounds bounds = centroid_bounds_30(ctx, boxes, n, s);
    const MortonFrame frame = morton_frame_of(ctx, boxes, n, s, config, &bounds);
    DeviceArray<uint32_t> codes(n, ctx, "Morton codes");
    morton_codes_30(ctx, boxes, n, s, frame, codes.data());
    if (trace) {
      trace->frame_exponent = exponent;
      trace->frame = frame;
      trace->codes = HostArray<uint64_t>(n);
      for (int32_t i = 0; i < n; ++i) trace->codes[i] = codes.data()[i];
    }
    t1 = stage("morton_codes");
    radix_sort_30(ctx, codes.data(), order.data(), n);
  } else
#endif
  {
    const MortonFrame frame = morton_frame_of(ctx, boxes, n, s, config);
    DeviceArray<uint64_t> codes(n, ctx, "Morton codes");
    morton_codes(ctx, boxes, n, s, frame, codes.data());
    if (trace) {
      trace->frame_exponent = exponent;
      trace->frame = frame;
      trace->codes = HostArray<uint64_t>(n);
      download(ctx, trace->codes.data(), codes.data(), n);
    }
    t1 = stage("morton_codes");
    sort_by_code(ctx, codes.data(), order.data(), n, config.morton_bits);
  }

  DeviceArray<float> lo(3 * static_cast<int64_t>(m), ctx, "node boxes"), hi(3 * static_cast<int64_t>(m), ctx, "node boxes");
  DeviceArray<int32_t> left(m, ctx, "node children"), right(m, ctx, "node children");
  const NodeArrays nodes{lo.data(), hi.data(), left.data(), right.data()};
  DeviceArray<Cluster> side_a(n, ctx, "clusters"), side_b(n, ctx, "clusters");
  first_clusters(ctx, n, boxes, order.data(), nodes, side_a.data());
  auto t2 = stage("sort");
  const IterationsResult iterations =
      iterate(ctx, n, s, config, policy, nodes, side_a.data(), side_b.data(), trace, progress, timings);
  side_a = DeviceArray<Cluster>();  // the collapse needs the memory more
  side_b = DeviceArray<Cluster>();
  auto t3 = stage("nearest_neighbours, mutual_merges, compaction");
  if (config.collapses()) {
    collapse(ctx, n, nodes, order.data(), s, config, iterations.batch_begin, download_trees ? &out->bvh : nullptr,
             trace);
    out->collapsed = true;
  }
  auto t4 = stage("collapse");
#if !PLOC_CUDA
  if (download_trees && policy.binary_ranges) out->binary.ranges = binary_ranges(ctx, n);
#endif
  if (download_trees) {
    out->binary.lo = lo.to_host();
    out->binary.hi = hi.to_host();
    out->binary.left = left.to_host();
    out->binary.right = right.to_host();
    out->binary.order = order.to_host();
  } else {
    ctx.synchronize("building");
  }
  out->iterations = iterations.iterations;
  out->batch_begin = iterations.batch_begin;
  out->frame_exponent = exponent;
  if (timings) {
    timings->morton_codes = elapsed(t0, t1);
    timings->sort = elapsed(t1, t2);
    timings->collapse = config.collapses() ? elapsed(t3, t4) : 0.0;
  }
}

// The primitive count's limits, before anything is read or allocated (config.h: kMaxPrimitives).
void check_count(size_t n) {
  if (n == 0) throw std::invalid_argument("no primitives (shape (0, 2, 3))");
  if (n > kMaxPrimitives)
    throw std::invalid_argument("too many primitives: " + std::to_string(n) + " > " + std::to_string(kMaxPrimitives) +
                                " (2^30 - 1: node ids are int32)");
}

// Rejects bad input before any build pass runs; returns the largest coordinate magnitude.
float check_input(Context& ctx, const float* device_boxes, const float* host_boxes, size_t n) {
  check_count(n);
  const int64_t count = static_cast<int64_t>(n);
  const BoxCheck summary = check_boxes(ctx, device_boxes, count);
  if (summary.first_bad < count)
    throw std::invalid_argument(describe_bad_primitive(host_boxes + 6 * summary.first_bad, summary.first_bad));
  return summary.largest;
}

// The input in the backend's memory: the caller's array itself where the backend reads host
// memory (native), else a device copy (CUDA).
struct Input {
  const float* boxes;
  DeviceArray<float> copy;
  Input(Context& ctx, const float* host, size_t n) : boxes(host) {
    if (Context::kHostMemory) return;
    copy = DeviceArray<float>(6 * n, ctx, "input boxes");
    upload(ctx, copy.data(), host, 6 * n);
    boxes = copy.data();
  }
};

int32_t clamped_radius(const Config& config, size_t n) {
  return static_cast<int32_t>(std::min<int64_t>(config.radius, std::max<int64_t>(1, int64_t(n) - 1)));
}

// Policy::sync_check, or PLOC_CUDA_SYNC_CHECK=1 in the environment (any other value but 0 or
// empty is an error, so a typo does not silently run without the checks).
bool sync_check_requested(const Policy& policy) {
  const char* env = std::getenv("PLOC_CUDA_SYNC_CHECK");
  if (!env || !*env || std::strcmp(env, "0") == 0) return policy.sync_check;
  if (std::strcmp(env, "1") == 0) return true;
  throw std::invalid_argument(std::string("PLOC_CUDA_SYNC_CHECK must be 0 or 1, got '") + env + "'");
}

// Context settings of one build, restored on every exit path.
struct BuildScope {
  Context& ctx;
  BuildScope(Context& c, const Policy& policy) : ctx(c) {
    ctx.limit_bytes = policy.memory_limit_bytes;
    ctx.parallel_threshold = policy.parallel_threshold;
    ctx.sync_check = sync_check_requested(policy);
  }
  ~BuildScope() {
    ctx.limit_bytes = 0;
    ctx.sync_check = false;
  }
};

}  // namespace

BuildOutput build_full(const float* boxes, size_t n, const Config& config, const Policy& policy, Trace* trace,
                       const Progress& progress) {
  check(config);
  check_count(n);
  auto start = Clock::now();
  Context& ctx = context();
  const size_t peak_before = ctx.peak_bytes;
  ctx.peak_bytes = ctx.live_bytes;
  const BuildScope scope(ctx, policy);
  BuildOutput out;
  {
    const auto boxes_start = Clock::now();
    Input input(ctx, boxes, n);
    const float largest = check_input(ctx, input.boxes, boxes, n);
    if (policy.stage_timings) {
      ctx.synchronize("boxes");
      out.timings.boxes = ms_since(boxes_start);
    }
    Config run_config = config;
    run_config.radius = clamped_radius(config, n);
    run(ctx, input.boxes, static_cast<int32_t>(n), largest, run_config, policy, trace, progress, &out);
  }
  out.peak_device_bytes = ctx.peak_bytes;
  ctx.build_finished();
  ctx.peak_bytes = std::max(peak_before, ctx.peak_bytes);
  out.timings.total = ms_since(start);
  return out;
}

Bvh canonical(const BinaryTree& binary) {
  const size_t m = binary.left.size(), n = binary.order.size();
  Bvh b;
  b.lo = HostArray<float>(3 * m);
  b.hi = HostArray<float>(3 * m);
  b.left = HostArray<int32_t>(m);
  b.right = HostArray<int32_t>(m);
  b.first = HostArray<int32_t>(m);
  b.count = HostArray<int32_t>(m);
  b.prims = HostArray<int32_t>(n);
  std::memcpy(b.lo.data(), binary.lo.data(), 3 * m * sizeof(float));
  std::memcpy(b.hi.data(), binary.hi.data(), 3 * m * sizeof(float));
  std::memcpy(b.left.data(), binary.left.data(), m * sizeof(int32_t));
  std::memcpy(b.right.data(), binary.right.data(), m * sizeof(int32_t));
  std::memcpy(b.prims.data(), binary.order.data(), n * sizeof(int32_t));
  for (size_t v = 0; v < m; ++v) {
    const bool leaf = v + 1 >= n;  // leaves are N-1 .. 2N-2
    b.first[v] = leaf ? static_cast<int32_t>(v - (n - 1)) : -1;
    b.count[v] = leaf ? 1 : 0;
  }
  return b;
}

Bvh build(const float* boxes, size_t n, const Config& config) {
  BuildOutput out = build_full(boxes, n, config);
  return out.collapsed ? std::move(out.bvh) : canonical(out.binary);
}

void give_back_host_memory(void* p, size_t bytes) noexcept { Context::give_back(p, bytes); }

const char* backend_name() { return kBackend; }

size_t working_memory_bytes() { return context().live_bytes; }

PLOC_NAMESPACE_END
