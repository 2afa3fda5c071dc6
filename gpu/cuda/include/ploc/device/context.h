// The seam between the backends: the executor a build runs on, and its working memory.
//
// Every pass (this folder, block/, native/) is written once against `Context`, the executor
// chosen here, as madmann91/bvh v2 passes an executor to its builders: the passes call
//   for_each_index(ctx, what, begin, end, f)   the parallel loop over indices
//   ctx.exec()                                 the Thrust execution policy (a few passes are Thrust calls)
//   DeviceArray<T>(n, ctx, what)               working memory, RAII; to_host() hands it to the caller
//   upload / download                          copies between the caller's memory and the backend's
// and `Context::kHostMemory` says whether the backend reads the caller's memory in place.
//   OmpExecutor  (executor_omp.h)   native: host memory, the worker pool, thrust::omp::par
//   CudaExecutor (executor_cuda.h)  CUDA: a stream, the device's memory pool, thrust::cuda::par_nosync
// What stays backend-specific sits in its own files and is named where it is included: CUDA's
// kernels with shared memory and the device-side iteration loop (iterate_cuda.cuh, block/, warp/),
// and the native AVX-512 and 30-bit radix sort paths (native/, radix_sort.h).
#pragma once

#include <cstddef>
#include <cstdint>
#include <utility>

#include "../arrays.h"
#include "../system.h"

#if PLOC_CUDA
#include "executor_cuda.h"
#else
#include "executor_omp.h"
#endif

PLOC_DETAIL_BEGIN

#if PLOC_CUDA
using Context = CudaExecutor;
#else
using Context = OmpExecutor;
#endif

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
    HostArray<T> out = ctx_ ? ctx_->to_host(data_, size_) : HostArray<T>();
    if (!data_) ctx_ = nullptr;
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

// f(i) for i in [begin, end): the executor's parallel loop, the pass named `what` (errors and
// the sync-check mode name it). `grain` (indices a thread claims at once) and `work` (elements
// the pass touches; end - begin unless given, compared with Policy::parallel_threshold) tune the
// native loop only.
template <class F>
void for_each_index(Context& ctx, const char* what, int64_t begin, int64_t end, F f, int64_t grain = 1024,
                    int64_t work = -1) {
  if (begin < end) ctx.for_each(what, begin, end, f, grain, work);
}

// Copies `n` elements between host and the backend's memory (a memcpy on the native backend).
template <class T>
void upload(Context& ctx, T* dst, const T* src, size_t n) {
  ctx.upload(dst, src, n);
}
template <class T>
void download(Context& ctx, T* dst, const T* src, size_t n) {
  ctx.download(dst, src, n);
}

PLOC_DETAIL_END
