// Native only: the worker pool behind for_each_index (device/context.h), a fork-join whose join
// waits for work, not for threads.
//
// An OpenMP parallel region ends at a barrier that every thread of the team must reach. On a
// machine shared with other work a worker the OS has not run yet holds that barrier for its whole
// time slice (milliseconds), although the calling thread already did every chunk: at load 9 on
// two cores a 69k-primitive build measured 37 ms instead of 8, most of it at such barriers. Here
// the caller and the workers claim chunks of one job from a shared counter, and the caller
// returns as soon as every claimed chunk is finished; a worker that wakes late finds the job gone
// and claims nothing. Which thread runs which chunk changes no result: the passes write disjoint
// outputs and reduce per chunk in index order.
//
// The claim counter packs the job's generation (high 24 bits) with the next index (low 40 bits),
// and a claim is one compare-and-swap, so a worker can only claim a chunk of the job it read;
// holding an unfinished chunk keeps the caller from returning, which keeps that job's functor
// alive while the worker reads and runs it. Idle workers spin briefly, then sleep on a condition
// variable (a short spin, as libgomp's GOMP_SPINCOUNT=1000 that native.py sets: spinning longer
// takes the CPU from the build's own threads on a loaded machine).
#pragma once

#include <omp.h>
#include <unistd.h>

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <thread>
#include <vector>

#include "../system.h"

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define PLOC_PAUSE() _mm_pause()
#else
#define PLOC_PAUSE() std::this_thread::yield()
#endif

PLOC_DETAIL_BEGIN

class WorkerPool {
 public:
  // One pool per process, its workers started on first use (warm_up does it at import).
  static WorkerPool& instance() {
    static WorkerPool* pool = new WorkerPool(std::max(1, omp_get_max_threads()));  // never joined: exit kills them
    return *pool;
  }

  int threads() const { return static_cast<int>(workers_.size()) + 1; }

  // f(i) for i in [begin, end), chunks of `grain` claimed by this thread and the workers. Another
  // thread's job in progress: this one runs on the calling thread alone (same result).
  template <class F>
  void run(int64_t begin, int64_t end, int64_t grain, const F& f) {
    // A process forked from this one has none of the workers (and maybe a mutex held by one).
    if (getpid() != owner_) {
      for (int64_t i = begin; i < end; ++i) f(i);
      return;
    }
    std::unique_lock<std::mutex> submit(submit_, std::try_to_lock);
    if (!submit.owns_lock() || workers_.empty()) {
      for (int64_t i = begin; i < end; ++i) f(i);
      return;
    }
    end_ = end;
    grain_ = grain;
    body_ = &f;
    call_ = [](const void* body, int64_t i0, int64_t i1) {
      const F& g = *static_cast<const F*>(body);
      for (int64_t i = i0; i < i1; ++i) g(i);
    };
    finished_.store(0, std::memory_order_relaxed);
    generation_ = (generation_ + 1) & kGenerationMask;
    claim_.store(pack(generation_, begin), std::memory_order_seq_cst);  // publishes the job
    if (sleepers_.load(std::memory_order_seq_cst) > 0) {
      { std::lock_guard<std::mutex> lock(sleep_); }
      wake_.notify_all();
    }
    work(generation_);
    const int64_t total = end - begin;
    for (int spins = 0; finished_.load(std::memory_order_acquire) < total; ++spins) {
      if (spins < 4096) PLOC_PAUSE();
      else std::this_thread::yield();  // a worker holding a chunk may need this core
    }
  }

 private:
  static constexpr int kIndexBits = 40;
  static constexpr uint64_t kIndexMask = (uint64_t(1) << kIndexBits) - 1;
  static constexpr uint64_t kGenerationMask = (uint64_t(1) << (64 - kIndexBits)) - 1;
  static constexpr int kSpin = 2000;  // idle checks before a worker sleeps (tens of microseconds)

  static uint64_t pack(uint64_t generation, int64_t index) {
    return (generation << kIndexBits) | static_cast<uint64_t>(index);
  }

  explicit WorkerPool(int threads) : owner_(getpid()) {
    for (int k = 1; k < threads; ++k) workers_.emplace_back([this] { serve(); });
    for (auto& w : workers_) w.detach();
  }

  // Claims and runs chunks of the job of `generation` until none is left. (A worker stalled
  // across 2^24 jobs could see the counter come back to the value it read; not a case to meet.)
  void work(uint64_t generation) {
    uint64_t seen = claim_.load(std::memory_order_acquire);
    for (;;) {
      if ((seen >> kIndexBits) != generation) return;
      const int64_t i0 = static_cast<int64_t>(seen & kIndexMask);
      const int64_t end = end_;  // read before the claim: only trusted once the claim succeeds
      if (i0 >= end) return;
      const int64_t grain = grain_;
      const int64_t i1 = i0 + grain < end ? i0 + grain : end;
      if (!claim_.compare_exchange_weak(seen, pack(generation, i1), std::memory_order_acq_rel,
                                        std::memory_order_acquire))
        continue;
      // The claim succeeded, so the counter still held this generation: no later job was
      // published since `seen` was read, and end_ and grain_ above are this job's; body_ and call_
      // stay so until this chunk is finished, since the caller waits for it.
      call_(body_, i0, i1);
      finished_.fetch_add(i1 - i0, std::memory_order_release);
      seen = claim_.load(std::memory_order_acquire);
    }
  }

  void serve() {
    uint64_t done = 0;
    for (;;) {
      uint64_t g = claim_.load(std::memory_order_acquire) >> kIndexBits;
      for (int spins = 0; g == done && spins < kSpin; ++spins) {
        PLOC_PAUSE();
        g = claim_.load(std::memory_order_acquire) >> kIndexBits;
      }
      if (g == done) {
        std::unique_lock<std::mutex> lock(sleep_);
        sleepers_.fetch_add(1, std::memory_order_seq_cst);
        while ((g = claim_.load(std::memory_order_seq_cst) >> kIndexBits) == done) wake_.wait(lock);
        sleepers_.fetch_sub(1, std::memory_order_relaxed);
      }
      done = g;
      work(g);
    }
  }

  const pid_t owner_;  // the process whose threads these are
  std::vector<std::thread> workers_;
  std::mutex submit_;  // one job at a time
  uint64_t generation_ = 0;
  std::atomic<uint64_t> claim_{0};
  std::atomic<int64_t> finished_{0};
  // The job: written by the caller before claim_ publishes it, read by workers after a claim.
  std::atomic<int64_t> end_{0}, grain_{1};
  std::atomic<const void*> body_{nullptr};
  std::atomic<void (*)(const void*, int64_t, int64_t)> call_{nullptr};
  std::mutex sleep_;
  std::condition_variable wake_;
  std::atomic<int> sleepers_{0};
};

PLOC_DETAIL_END
