// The part of an executor both backends share (device/context.h, executor_omp.h, executor_cuda.h).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "../errors.h"
#include "../system.h"

PLOC_DETAIL_BEGIN

// What both executors account for: the bytes a build holds, its high-water mark, and the
// build's Policy (context.h's BuildScope sets them).
struct ExecutorState {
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
};

PLOC_DETAIL_END
