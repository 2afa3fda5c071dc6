// The native executor (device/context.h picks it when the host compiler builds): the OpenMP
// "device" is the host, so working memory is uninitialised host memory, reused between builds
// (BlockCache), that a finished build hands over to its output without a copy; the parallel loop
// is the worker pool (native/pool.h); exec() is thrust::omp::par for the Thrust calls that remain.
#pragma once

#include <omp.h>
#include <thrust/system/omp/execution_policy.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <map>
#include <mutex>
#include <string>

#include <sys/mman.h>

#include "../arrays.h"
#include "../errors.h"
#include "../native/pool.h"
#include "executor_state.h"

PLOC_DETAIL_BEGIN

constexpr size_t kHugePage = size_t(2) << 20;
constexpr size_t kHugeBlockMin = size_t(1) << 20;

// The bytes a block for `bytes` really holds (fresh_block: a large block is whole huge pages).
// The cache files blocks by it, so a request takes any freed block of its capacity: at 10M
// primitives the node children (2N - 1 int32) get the radix sort's pairs (N uint64), 4 bytes
// smaller and the same huge pages, instead of 160 MB of fresh memory.
constexpr size_t block_capacity(size_t bytes) {
  return bytes < kHugeBlockMin ? bytes : (bytes + kHugePage - 1) / kHugePage * kHugePage;
}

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
    bytes = block_capacity(bytes);
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = blocks_.find(bytes);
    if (it == blocks_.end()) return nullptr;
    void* p = it->second;
    blocks_.erase(it);
    cached_ -= bytes;
    return p;
  }
  void give_back(void* p, size_t bytes) noexcept {
    bytes = block_capacity(bytes);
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

// A new block from the system. A build's first touch of fresh memory is most of what a cold
// build costs beyond a warm one: on the lab's VM 0.5-1 GB/s in 4 KiB pages (4-8 us a page, two
// threads no faster than one), usually 2-10 GB/s in 2 MiB pages, though now and then no faster
// (the host's side of a fault varies with what it last backed). So a block of kHugeBlockMin or
// more is 2 MiB-aligned, rounded up to whole huge pages and marked MADV_HUGEPAGE (a hint: without
// a free huge page the kernel maps 4 KiB pages as before); the rounding costs at most one huge
// page of resident memory per block. Measured cold as cpu_bench --cold runs it (an obvhs process,
// then `ploc build`), 8 rounds interleaved with and without, load about 4: bunny build_seconds
// median 28.1 -> 13.5 ms, igea_x3 286 -> 203 ms; at 10M, two runs of 2-3 fresh processes each
// gave 4.6 -> 3.1 s and 5.3 -> 5.9 s.
inline void* fresh_block(size_t bytes) {
  if (bytes < kHugeBlockMin) return std::malloc(bytes);
  const size_t whole = block_capacity(bytes);
  void* p = std::aligned_alloc(kHugePage, whole);
  if (p) madvise(p, whole, MADV_HUGEPAGE);  // advice only: a refusal leaves 4 KiB pages
  return p;
}

struct OmpExecutor : ExecutorState {
  static constexpr bool kHostMemory = true;  // the caller's input is read in place

  static OmpExecutor& for_this_thread() {
    static thread_local OmpExecutor ctx;
    return ctx;
  }

  // Freed working memory is kept for the next build (a renderer rebuilds every frame): a block of
  // the same size comes back without malloc or the page faults of fresh memory (BlockCache,
  // one per process). Memory handed to the caller (to_host) leaves the accounting; the
  // Python module gives it back to the cache when numpy frees the array (give_back), so the
  // next build's outputs land in pages already mapped.
  OmpExecutor() = default;
  OmpExecutor(const OmpExecutor&) = delete;
  OmpExecutor& operator=(const OmpExecutor&) = delete;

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

  // A finished build's array as a host array: the block itself, no copy; it leaves the accounting.
  template <class T>
  HostArray<T> to_host(T*& data, size_t& size) {
    HostArray<T> out(data, size);
    disown(size * sizeof(T));
    data = nullptr;
    size = 0;
    return out;
  }

  // f(i) for i in [begin, end): on the calling thread when `work` (elements touched; end - begin
  // unless given) is below the policy's threshold, else the calling thread and the worker pool
  // claim chunks of `grain` indices from a shared counter and the call returns when every chunk
  // is done, so a thread the OS runs late finds the work done rather than holding the others up.
  template <class F>
  void for_each(const char*, int64_t begin, int64_t end, F f, int64_t grain, int64_t work) {
    WorkerPool& pool = WorkerPool::instance();
    if ((work < 0 ? end - begin : work) < parallel_threshold || pool.threads() == 1) {
      for (int64_t i = begin; i < end; ++i) f(i);
      return;
    }
    pool.run(begin, end, grain, f);
  }

  template <class T>
  void upload(T* dst, const T* src, size_t n) {
    if (n) std::memcpy(dst, src, n * sizeof(T));
  }
  template <class T>
  void download(T* dst, const T* src, size_t n) {
    if (n) std::memcpy(dst, src, n * sizeof(T));
  }

  // The cache keeps room for the next build's working memory and this one's outputs.
  void build_finished() { BlockCache::instance().keep_for(peak_bytes); }
  static void give_back(void* p, size_t bytes) noexcept {
    if (p) BlockCache::instance().give_back(p, bytes);
  }
};

PLOC_DETAIL_END
