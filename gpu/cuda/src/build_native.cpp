// The native backend: the one PLOC source (build.inl) compiled by the host compiler with Thrust's
// OpenMP device system. Runs on any CPU; the shared tests compare it with the reference.
#include "build.inl"
#include "trace_rays.inl"
#include "window_bench.inl"

PLOC_NAMESPACE_BEGIN
using namespace detail;  // the passes (include/ploc/device, block, native)

std::string unavailable_reason() { return ""; }

void warm_up() {
  // The worker pool (native/pool.h) and libgomp's team (the Thrust calls that remain) start their
  // threads on first use: starting them now takes the thread start-up (about a millisecond, more
  // on a loaded machine) out of the first build.
  (void)detail::WorkerPool::instance();
#pragma omp parallel
  { (void)omp_get_thread_num(); }
}

// Host clock around whole builds (input copy and checks included, as a caller would pay them).
BenchResult bench(const float* boxes, size_t n, const Config& config, int repeats, const Policy& policy) {
  BenchResult result;
  Policy quiet = policy;
  quiet.stage_timings = false;
  for (int k = 0; k < repeats; ++k) {
    BuildOutput out = build_full(boxes, n, config, quiet);
    result.milliseconds.push_back(out.timings.total);
    result.peak_device_bytes = out.peak_device_bytes;
    result.iterations = out.iterations;
    result.batch_begin = out.batch_begin;
  }
  return result;
}

std::string device_description() { return "CPU (Thrust OpenMP backend)"; }
double device_bandwidth_gbs() { return 0.0; }

PLOC_NAMESPACE_END
