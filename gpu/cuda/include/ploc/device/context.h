// The backend's execution context and its working memory.
//
// Native: the OpenMP "device" is the host, so DeviceArray is uninitialised host memory (reused
// between builds) that a finished build hands over to its output without a copy, and exec() is
// thrust::omp::par.
// CUDA: one stream per context, allocations from the device's stream-ordered pool
// (cudaMallocAsync, kept between builds), a high-water mark of the bytes held (the peak device
// memory the benchmark reports), and exec() = thrust::cuda::par_nosync on that stream with the
// same allocator for Thrust's temporaries, so no Thrust call synchronises behind our back.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <map>
#include <string>
#include <utility>

#include "../arrays.h"
#include "../errors.h"
#include "../system.h"

#if PLOC_CUDA
#include <cuda_runtime.h>
#include <thrust/system/cuda/execution_policy.h>
#else
#include <omp.h>

#include <atomic>
#include <mutex>
#include <thrust/system/omp/execution_policy.h>

#include "../native/pool.h"
#endif
#include <thrust/for_each.h>
#include <thrust/iterator/counting_iterator.h>

PLOC_NAMESPACE_BEGIN

#if PLOC_CUDA
inline void cuda_check(cudaError_t status, const char* what) {
  if (status == cudaSuccess) return;
  const std::string message = std::string(what) + ": " + cudaGetErrorName(status) + " (" + cudaGetErrorString(status) + ")";
  (void)cudaGetLastError();  // clear a non-sticky error so the next build starts clean
  if (status == cudaErrorMemoryAllocation) throw OutOfMemory("out of device memory: " + message);
  throw DeviceError("CUDA error in " + message);
}
#endif

#if !PLOC_CUDA
// The native backend's cache of freed blocks, shared by every thread's Context (a mutex: a build
// takes a few dozen blocks). At most kCacheBytes stay cached, or twice the largest build's peak
// working memory when that is more (keep_for): rebuilding while the previous build's outputs are
// still alive then finds its working arrays and the outputs of the build before in the cache
// (measured at 10M primitives: with a fixed 1 GiB each rebuild took about 110,000 page faults,
// 430 MB faulted in again; with this cap none). A block past the cap is freed. The cache costs
// that much resident memory for the life of the process: $PLOC_NATIVE_CACHE_BYTES (read once, at
// the first build) fixes the cap instead, 0 turning the cache off for a caller who builds once.
class BlockCache {
 public:
  static constexpr size_t kCacheBytes = size_t(1) << 30;
  void keep_for(size_t peak_bytes) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!fixed_) cap_ = std::max(cap_, 2 * peak_bytes);
  }
  static BlockCache& instance() {
    static BlockCache* cache = new BlockCache;  // never destroyed: numpy may give blocks back at exit
    return *cache;
  }
  BlockCache() {
    if (const char* text = std::getenv("PLOC_NATIVE_CACHE_BYTES")) {
      char* end = nullptr;
      const unsigned long long bytes = std::strtoull(text, &end, 10);
      if (end != text && *end == '\0') cap_ = static_cast<size_t>(bytes), fixed_ = true;
    }
  }
  void* take(size_t bytes) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = blocks_.find(bytes);
    if (it == blocks_.end()) return nullptr;
    void* p = it->second;
    blocks_.erase(it);
    cached_ -= bytes;
    return p;
  }
  void give_back(void* p, size_t bytes) noexcept {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (cached_ + bytes <= cap_) {
        try {
          blocks_.emplace(bytes, p);
          cached_ += bytes;
          return;
        } catch (...) {
        }
      }
    }
    std::free(p);
  }

 private:
  std::mutex mutex_;
  std::multimap<size_t, void*> blocks_;
  size_t cached_ = 0;
  size_t cap_ = kCacheBytes;
  bool fixed_ = false;  // $PLOC_NATIVE_CACHE_BYTES set the cap
};

// A new block from the system. (Transparent huge pages were tried for the large blocks, 2 MiB
// aligned with MADV_HUGEPAGE: a cold 10M-primitive build took 8.7 s instead of 5.1 s on the
// lab machine, the kernel's huge-page faults costing more than the 4 KiB ones they replace.)
inline void* fresh_block(size_t bytes) { return std::malloc(bytes); }
#endif

struct Context {
  size_t live_bytes = 0;
  size_t peak_bytes = 0;
  size_t limit_bytes = 0;  // Policy::memory_limit_bytes of the build in progress
  int64_t parallel_threshold = 32768;  // Policy::parallel_threshold (native)
  bool sync_check = false;             // Policy::sync_check (CUDA)

  void check_limit(size_t bytes, const char* what) const {
    if (limit_bytes && live_bytes + bytes > limit_bytes)
      throw OutOfMemory("out of device memory allocating " + std::to_string(bytes) + " bytes for " + what + " (" +
                        std::to_string(live_bytes) + " bytes held, limit " + std::to_string(limit_bytes) + ")");
  }
#if PLOC_CUDA
  cudaStream_t stream = nullptr;
  Context() {
    cuda_check(cudaStreamCreateWithFlags(&stream, cudaStreamNonBlocking), "creating the build stream");
    // Keep freed memory in the pool: a later build of the same size allocates without the driver.
    int device = 0;
    cuda_check(cudaGetDevice(&device), "querying the current device");
    cudaMemPool_t pool;
    cuda_check(cudaDeviceGetDefaultMemPool(&pool, device), "querying the memory pool");
    uint64_t keep = UINT64_MAX;
    cuda_check(cudaMemPoolSetAttribute(pool, cudaMemPoolAttrReleaseThreshold, &keep), "configuring the memory pool");
  }
  ~Context() {
    if (stream) {
      cudaStreamSynchronize(stream);
      cudaStreamDestroy(stream);
    }
  }
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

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
    Context* ctx;
    char* allocate(std::ptrdiff_t n) { return static_cast<char*>(ctx->allocate(static_cast<size_t>(n), "thrust temporary storage")); }
    void deallocate(char* p, size_t n) noexcept { ctx->release(p, n); }
  };
  auto exec() { return thrust::cuda::par_nosync(ThrustAllocator{this}).on(stream); }
#else
  // Freed working memory is kept for the next build (a renderer rebuilds every frame): a block of
  // the same size comes back without malloc or the page faults of fresh memory (BlockCache,
  // one per process). Memory handed to the caller (to_host) leaves the accounting; the
  // Python module gives it back to the cache when numpy frees the array (give_back), so the
  // next build's outputs land in pages already mapped.
  Context() = default;
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  void* allocate(size_t bytes, const char* what) {
    check_limit(bytes, what);
    void* p = bytes ? BlockCache::instance().take(bytes) : nullptr;
    if (bytes && !p) {
      p = fresh_block(bytes);
      if (!p) throw OutOfMemory("out of memory allocating " + std::to_string(bytes) + " bytes for " + what);
    }
    live_bytes += bytes;
    if (live_bytes > peak_bytes) peak_bytes = live_bytes;
    return p;
  }
  void release(void* p, size_t bytes) noexcept {
    live_bytes -= bytes;
    if (p) BlockCache::instance().give_back(p, bytes);
  }
  // The memory leaves the cache's accounting (its new owner frees it).
  void disown(size_t bytes) noexcept { live_bytes -= bytes; }
  void synchronize(const char*) {}
  void launched(const char*) {}  // the host ran the pass to its end already
  auto exec() { return thrust::omp::par; }
#endif
};

// Working memory of one pass or one build; freed (stream-ordered) when it goes out of scope.
template <class T>
class DeviceArray {
 public:
  DeviceArray() = default;
  DeviceArray(size_t n, Context& ctx, const char* what)
      : ctx_(&ctx), data_(static_cast<T*>(ctx.allocate(n * sizeof(T), what))), size_(n) {}
  ~DeviceArray() { reset(); }
  DeviceArray(DeviceArray&& o) noexcept { *this = std::move(o); }
  DeviceArray& operator=(DeviceArray&& o) noexcept {
    if (this != &o) {
      reset();
      ctx_ = std::exchange(o.ctx_, nullptr);
      data_ = std::exchange(o.data_, nullptr);
      size_ = std::exchange(o.size_, 0);
    }
    return *this;
  }
  DeviceArray(const DeviceArray&) = delete;
  DeviceArray& operator=(const DeviceArray&) = delete;

  T* data() const { return data_; }
  size_t size() const { return size_; }

  // The contents as a host array: a copy from the device (CUDA), or the memory itself (native).
  HostArray<T> to_host() {
    HostArray<T> out;
#if PLOC_CUDA
    out = HostArray<T>(size_);
    if (size_) {
      cuda_check(cudaMemcpyAsync(out.data(), data_, size_ * sizeof(T), cudaMemcpyDeviceToHost, ctx_->stream),
                 "copying results to the host");
      ctx_->synchronize("copying results to the host");
    }
#else
    out = HostArray<T>(data_, size_);  // the block itself: no copy
    if (ctx_) ctx_->disown(size_ * sizeof(T));
    ctx_ = nullptr;
    data_ = nullptr;
    size_ = 0;
#endif
    return out;
  }

 private:
  void reset() noexcept {
    if (ctx_) ctx_->release(data_, size_ * sizeof(T));
    ctx_ = nullptr;
    data_ = nullptr;
    size_ = 0;
  }
  Context* ctx_ = nullptr;
  T* data_ = nullptr;
  size_t size_ = 0;
};

// f(i) for i in [begin, end): the backend's parallel loop, the pass named `what` (errors and the
// sync-check mode name it). CUDA: one thread per index. Native:
// on the calling thread when `work` (elements touched; end - begin unless given) is below the
// policy's threshold, else the calling thread and the worker pool claim chunks of `grain` indices
// from a shared counter and the call returns when every chunk is done, so a thread the OS runs
// late finds the work done rather than holding the others up (native/pool.h).
template <class F>
void for_each_index(Context& ctx, const char* what, int64_t begin, int64_t end, F f, int64_t grain = 1024,
                    int64_t work = -1) {
  if (begin >= end) return;
#if PLOC_CUDA
  (void)grain;
  (void)work;
  thrust::for_each(ctx.exec(), thrust::counting_iterator<int64_t>(begin), thrust::counting_iterator<int64_t>(end), f);
  ctx.launched(what);
#else
  (void)what;
  detail::WorkerPool& pool = detail::WorkerPool::instance();
  if ((work < 0 ? end - begin : work) < ctx.parallel_threshold || pool.threads() == 1) {
    for (int64_t i = begin; i < end; ++i) f(i);
    return;
  }
  pool.run(begin, end, grain, f);
#endif
}

// Copies `n` elements between host and the backend's memory (a memcpy on the native backend).
template <class T>
void upload(Context& ctx, T* dst, const T* src, size_t n) {
#if PLOC_CUDA
  cuda_check(cudaMemcpyAsync(dst, src, n * sizeof(T), cudaMemcpyHostToDevice, ctx.stream), "copying input to the device");
#else
  (void)ctx;
  if (n) std::memcpy(dst, src, n * sizeof(T));
#endif
}
template <class T>
void download(Context& ctx, T* dst, const T* src, size_t n) {
#if PLOC_CUDA
  if (!n) return;
  cuda_check(cudaMemcpyAsync(dst, src, n * sizeof(T), cudaMemcpyDeviceToHost, ctx.stream), "copying results to the host");
  ctx.synchronize("copying results to the host");
#else
  (void)ctx;
  if (n) std::memcpy(dst, src, n * sizeof(T));
#endif
}

PLOC_NAMESPACE_END
