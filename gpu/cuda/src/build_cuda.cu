// The CUDA backend: the one PLOC source (build.inl) compiled by nvcc. Thrust runs on the CUDA
// system here, and the `#if PLOC_CUDA` seams switch in the GPU fast paths: CUB's radix sort
// (device/morton_codes.h), the shared-memory window search and the device-side iteration loop
// (device/iterate_cuda.cuh).
#include <cuda_runtime.h>

#include <cstdio>

#include "build.inl"
#include "trace_rays.inl"

PLOC_NAMESPACE_BEGIN
using namespace detail;  // the passes (include/ploc/device, block, native)

void warm_up() {}  // api.h: the first build makes the device context (and reports a missing device)

std::string unavailable_reason() {
  int count = 0;
  const cudaError_t status = cudaGetDeviceCount(&count);
  if (status != cudaSuccess) {
    (void)cudaGetLastError();
    return std::string("no CUDA device: ") + cudaGetErrorString(status);
  }
  if (count == 0) return "no CUDA device: none found";
  int device = 0, major = 0, minor = 0;
  cudaGetDevice(&device);
  cudaDeviceGetAttribute(&major, cudaDevAttrComputeCapabilityMajor, device);
  cudaDeviceGetAttribute(&minor, cudaDevAttrComputeCapabilityMinor, device);
  if (major < 8)
    return "CUDA device of compute capability " + std::to_string(major) + "." + std::to_string(minor) +
           ": this build carries code for 8.0 and later";
  return "";
}

std::string device_description() {
  int device = 0;
  cuda_check(cudaGetDevice(&device), "querying the device");
  cudaDeviceProp p{};
  cuda_check(cudaGetDeviceProperties(&p, device), "querying the device");
  int driver = 0, runtime = 0;
  cudaDriverGetVersion(&driver);
  cudaRuntimeGetVersion(&runtime);
  char text[512];
  std::snprintf(text, sizeof text, "%s, compute capability %d.%d, %d SMs, %.1f GiB, driver %d, runtime %d", p.name,
                p.major, p.minor, p.multiProcessorCount, p.totalGlobalMem / 1073741824.0, driver, runtime);
  return text;
}

// Peak DRAM bandwidth from the memory clock (kHz) and bus width (bits), double data rate.
double device_bandwidth_gbs() {
  int device = 0, clock_khz = 0, bus_bits = 0;
  cuda_check(cudaGetDevice(&device), "querying the device");
  cuda_check(cudaDeviceGetAttribute(&clock_khz, cudaDevAttrMemoryClockRate, device), "querying the memory clock");
  cuda_check(cudaDeviceGetAttribute(&bus_bits, cudaDevAttrGlobalMemoryBusWidth, device), "querying the bus width");
  return 2.0 * clock_khz * 1e3 * (bus_bits / 8.0) / 1e9;
}

BenchResult bench(const float* boxes, size_t n, const Config& config, int repeats, const Policy& policy) {
  check(config);
  check_count(n);
  Context& ctx = context();
  const BuildScope scope(ctx, policy);
  BenchResult result;
  Input input(ctx, boxes, n);
  const float largest = check_input(ctx, input.boxes, boxes, n);
  Config run_config = config;
  run_config.radius = clamped_radius(config, n);
  Policy quiet = policy;
  quiet.stage_timings = false;
  cudaEvent_t begin, end;
  cuda_check(cudaEventCreate(&begin), "creating timing events");
  cuda_check(cudaEventCreate(&end), "creating timing events");
  try {
    for (int k = 0; k < repeats; ++k) {
      ctx.peak_bytes = ctx.live_bytes;
      BuildOutput out;
      cuda_check(cudaEventRecord(begin, ctx.stream), "timing a build");
      run(ctx, input.boxes, static_cast<int32_t>(n), largest, run_config, quiet, nullptr, {}, &out, false);
      cuda_check(cudaEventRecord(end, ctx.stream), "timing a build");
      cuda_check(cudaEventSynchronize(end), "timing a build");
      float ms = 0;
      cuda_check(cudaEventElapsedTime(&ms, begin, end), "timing a build");
      result.milliseconds.push_back(ms);
      result.peak_device_bytes = std::max(result.peak_device_bytes, ctx.peak_bytes);
      result.iterations = out.iterations;
      result.batch_begin = out.batch_begin;
    }
  } catch (...) {
    cudaEventDestroy(begin);
    cudaEventDestroy(end);
    throw;
  }
  cudaEventDestroy(begin);
  cudaEventDestroy(end);
  return result;
}

PLOC_NAMESPACE_END
