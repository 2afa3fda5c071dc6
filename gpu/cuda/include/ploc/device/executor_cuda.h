// The CUDA executor (device/context.h picks it when nvcc compiles): one stream per host thread,
// allocations from the device's stream-ordered pool (cudaMallocAsync, kept between builds), a
// high-water mark of the bytes held (the peak device memory the benchmark reports), and
// exec() = thrust::cuda::par_nosync on that stream with the same allocator for Thrust's
// temporaries, so no Thrust call synchronises behind our back. Results are copied to the host.
#pragma once

#include <cuda_runtime.h>
#include <thrust/for_each.h>
#include <thrust/iterator/counting_iterator.h>
#include <thrust/system/cuda/execution_policy.h>

#include <memory>
#include <string>

#include "../arrays.h"
#include "../errors.h"
#include "executor_state.h"

PLOC_DETAIL_BEGIN

inline void cuda_check(cudaError_t status, const char* what) {
  if (status == cudaSuccess) return;
  const std::string message = std::string(what) + ": " + cudaGetErrorName(status) + " (" + cudaGetErrorString(status) + ")";
  (void)cudaGetLastError();  // clear a non-sticky error so the next build starts clean
  if (status == cudaErrorMemoryAllocation) throw OutOfMemory("out of device memory: " + message);
  throw DeviceError("CUDA error in " + message);
}
struct CudaExecutor : ExecutorState {
  static constexpr bool kHostMemory = false;  // the input is copied to the device, results back

  // One stream and pool user per host thread; created on first use, so a machine without a
  // device fails here with a DeviceError that says so.
  static CudaExecutor& for_this_thread() {
    static thread_local std::unique_ptr<CudaExecutor> ctx;
    if (!ctx) ctx = std::make_unique<CudaExecutor>();
    return *ctx;
  }

  cudaStream_t stream = nullptr;
  CudaExecutor() {
    cuda_check(cudaStreamCreateWithFlags(&stream, cudaStreamNonBlocking), "creating the build stream");
    // Keep freed memory in the pool: a later build of the same size allocates without the driver.
    int device = 0;
    cuda_check(cudaGetDevice(&device), "querying the current device");
    cudaMemPool_t pool;
    cuda_check(cudaDeviceGetDefaultMemPool(&pool, device), "querying the memory pool");
    uint64_t keep = UINT64_MAX;
    cuda_check(cudaMemPoolSetAttribute(pool, cudaMemPoolAttrReleaseThreshold, &keep), "configuring the memory pool");
  }
  ~CudaExecutor() {
    if (stream) {
      cudaStreamSynchronize(stream);
      cudaStreamDestroy(stream);
    }
  }
  CudaExecutor(const CudaExecutor&) = delete;
  CudaExecutor& operator=(const CudaExecutor&) = delete;

  void* allocate(size_t bytes, const char* what) {
    void* p = nullptr;
    if (bytes == 0) return nullptr;
    check_limit(bytes, what);
    const cudaError_t status = cudaMallocAsync(&p, bytes, stream);
    if (status != cudaSuccess) {
      (void)cudaGetLastError();
      if (status == cudaErrorMemoryAllocation)
        throw OutOfMemory("out of device memory allocating " + std::to_string(bytes >> 20) + " MiB for " + what +
                          " (" + std::to_string(live_bytes >> 20) + " MiB already held by this build)");
      cuda_check(status, what);
    }
    live_bytes += bytes;
    if (live_bytes > peak_bytes) peak_bytes = live_bytes;
    return p;
  }
  void release(void* p, size_t bytes) noexcept {
    if (!p) return;
    cudaFreeAsync(p, stream);
    live_bytes -= bytes;
  }
  void synchronize(const char* what) { cuda_check(cudaStreamSynchronize(stream), what); }
  // After the launch of a kernel or device pass named `what`: a launch error is reported now,
  // and in the sync-check mode (Policy::sync_check) the pass is waited for, so a fault it causes
  // is reported under its own name rather than at the next synchronisation.
  void launched(const char* what) {
    cuda_check(cudaGetLastError(), what);
    if (sync_check) synchronize(what);
  }

  // Thrust's temporaries come from the same pool, on the same stream.
  struct ThrustAllocator {
    using value_type = char;
    CudaExecutor* ctx;
    char* allocate(std::ptrdiff_t n) { return static_cast<char*>(ctx->allocate(static_cast<size_t>(n), "thrust temporary storage")); }
    void deallocate(char* p, size_t n) noexcept { ctx->release(p, n); }
  };
  auto exec() { return thrust::cuda::par_nosync(ThrustAllocator{this}).on(stream); }

  // A finished build's array as a host array: a copy; the device block is freed with its owner.
  template <class T>
  HostArray<T> to_host(T*& data, size_t& size) {
    HostArray<T> out(size);
    if (size) {
      cuda_check(cudaMemcpyAsync(out.data(), data, size * sizeof(T), cudaMemcpyDeviceToHost, stream),
                 "copying results to the host");
      synchronize("copying results to the host");
    }
    return out;
  }

  // f(i) for i in [begin, end), one device thread per index.
  template <class F>
  void for_each(const char* what, int64_t begin, int64_t end, F f, int64_t, int64_t) {
    thrust::for_each(exec(), thrust::counting_iterator<int64_t>(begin), thrust::counting_iterator<int64_t>(end), f);
    launched(what);
  }

  template <class T>
  void upload(T* dst, const T* src, size_t n) {
    cuda_check(cudaMemcpyAsync(dst, src, n * sizeof(T), cudaMemcpyHostToDevice, stream), "copying input to the device");
  }
  template <class T>
  void download(T* dst, const T* src, size_t n) {
    if (!n) return;
    cuda_check(cudaMemcpyAsync(dst, src, n * sizeof(T), cudaMemcpyDeviceToHost, stream), "copying results to the host");
    synchronize("copying results to the host");
  }

  void build_finished() {}
  // Memory of a result array the caller is done with (api.h give_back_host_memory).
  static void give_back(void* p, size_t) noexcept { std::free(p); }
};

PLOC_DETAIL_END
