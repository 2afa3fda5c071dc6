// Native only: what bounds the window search on this CPU (api.h window_bench, vector_pipes),
// for reference/cli/programs/window_bound.py. The tile is timed on one thread over the first
// iteration's clusters, the same WindowTileSearch the build runs; the clock and the vector pipes
// are measured by chains of instructions whose cycles are known. Included after build.inl
// (build_native.cpp), whose Clock and ms_since it times with.
#include <algorithm>
#include <stdexcept>
#include <string>
#include <vector>

#if defined(__AVX2__)
#include <immintrin.h>
#endif

PLOC_NAMESPACE_BEGIN
namespace {

// Cycles per second of this core: a chain of dependent integer adds retires one a cycle.
double measured_clock_ghz() {
#if defined(__x86_64__)
  constexpr int64_t kAdds = 200'000'000;
  double best = 0.0;
  for (int round = 0; round < 3; ++round) {
    int64_t x = 0;
    const auto t = Clock::now();
    asm volatile(
        "mov %1, %%rcx\n"
        "1:\n"
        "add $1, %0\n add $1, %0\n add $1, %0\n add $1, %0\n"
        "sub $4, %%rcx\n"
        "jnz 1b\n"
        : "+r"(x)
        : "r"(kAdds)
        : "rcx", "cc");
    best = std::max(best, kAdds / (ms_since(t) * 1e6));
  }
  return best;
#else
  return 0.0;
#endif
}

#if defined(__AVX2__)
// Instructions a cycle of one kind over 8 independent chains (more than any latency needs in
// flight), 8 floats each: how many pipes take it. Op is a functor on __m256.
// `k` keeps every value normal and the operation from folding (x·1 would be x).
template <class Op>
double per_cycle(Op op, float k, double ghz) {
  constexpr int kSteps = 20'000'000;
  const __m256 c = _mm256_set1_ps(k);
  __m256 a0 = c, a1 = c, a2 = c, a3 = c, a4 = c, a5 = c, a6 = c, a7 = c;
  const auto t = Clock::now();
  for (int i = 0; i < kSteps; ++i) {
    a0 = op(a0, c), a1 = op(a1, c), a2 = op(a2, c), a3 = op(a3, c);
    a4 = op(a4, c), a5 = op(a5, c), a6 = op(a6, c), a7 = op(a7, c);
    // Keeps the chains in registers and the compiler from folding them.
    asm volatile("" : "+x"(a0), "+x"(a1), "+x"(a2), "+x"(a3), "+x"(a4), "+x"(a5), "+x"(a6), "+x"(a7));
  }
  return 8.0 * kSteps / (ms_since(t) * ghz * 1e6);
}
#endif

}  // namespace

WindowBenchResult window_bench(const float* boxes, size_t n, const Config& config, int32_t clusters, int repeats,
                               const Policy& policy) {
  if (clusters < 2 || static_cast<size_t>(clusters) > n)
    throw std::invalid_argument("window_bench: clusters must be in [2, " + std::to_string(n) + "], got " +
                                std::to_string(clusters));
  if (repeats < 1) throw std::invalid_argument("window_bench: repeats must be at least 1");
  // The first iteration's input is the sorted leaves (device/clustering.h: first_clusters),
  // rebuilt from the binary tree a build returns: leaf i is node n - 1 + i.
  Config binary = config;
  binary.leaves = 1;
  const BuildOutput out = build_full(boxes, n, binary, policy);
  const int64_t first_leaf = static_cast<int64_t>(n) - 1;
  std::vector<Cluster> window(static_cast<size_t>(clusters));
  for (int32_t i = 0; i < clusters; ++i) {
    Cluster& c = window[i];
    for (int k = 0; k < 3; ++k) {
      c.lo[k] = out.binary.lo[3 * (first_leaf + i) + k];
      c.hi[k] = out.binary.hi[3 * (first_leaf + i) + k];
    }
    c.id = static_cast<int32_t>(first_leaf + i);
    c.unused = 0;
  }
  const float s = frame_scale(out.frame_exponent);
  const int32_t radius = static_cast<int32_t>(std::min<int64_t>(config.radius, clusters - 1));
  const int32_t tile = std::max(policy.search_tile, 1);
  const int32_t tiles = (clusters + tile - 1) / tile;
  WindowBenchResult result;
  result.nn.assign(static_cast<size_t>(clusters), -1);
  const WindowTileSearch search{window.data(), s, clusters, radius, tile, config.ties, result.nn.data(), nullptr};
  for (int k = 0; k < repeats; ++k) {
    const auto t = Clock::now();
    for (int32_t i = 0; i < tiles; ++i) search(i);
    result.milliseconds.push_back(ms_since(t));
  }
  result.radius = radius;
#if PLOC_WINDOW_AVX512
  result.tile = "avx512";
#elif PLOC_WINDOW_AVX2
  result.tile = "avx2";
#else
  result.tile = "portable";
#endif
  return result;
}

VectorPipes vector_pipes() {
  VectorPipes p;
  p.clock_ghz = measured_clock_ghz();
#if defined(__AVX2__)
  if (p.clock_ghz > 0) {
    const auto max = [](__m256 a, __m256 c) { return _mm256_max_ps(a, c); };
    const auto add = [](__m256 a, __m256 c) { return _mm256_add_ps(a, c); };
    const auto mul = [](__m256 a, __m256 c) { return _mm256_mul_ps(a, c); };
    const float decay = 0.9999999f;  // 1 - 2^-23: 20M products of it stay above 0.09
    p.max_per_cycle = per_cycle(max, 1.0f, p.clock_ghz);
    p.add_per_cycle = per_cycle(add, 1.0f, p.clock_ghz);
    p.mul_per_cycle = per_cycle(mul, decay, p.clock_ghz);
    // Pairs of two kinds: a pair retires no faster than either kind alone where they share pipes.
    p.max_add_per_cycle = 2.0 * per_cycle([&](__m256 a, __m256 c) { return add(max(a, c), c); }, 1.0f, p.clock_ghz);
    p.max_mul_per_cycle = 2.0 * per_cycle([&](__m256 a, __m256 c) { return mul(max(a, c), c); }, decay, p.clock_ghz);
  }
#endif
  return p;
}

PLOC_NAMESPACE_END
