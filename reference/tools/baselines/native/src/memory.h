// Vec<T>: std::vector storage that is neither zero-filled (every element is written by a pass
// before it is read) nor faulted in 4 KiB at a time: blocks of 4 MiB and more are 2 MiB aligned
// and advised MADV_HUGEPAGE. A 5M-primitive build touches about a gigabyte of fresh memory, and
// on this machine (a KVM guest) its page faults and zero fill cost as much as the passes.
#pragma once

#include <sys/mman.h>

#include <cstddef>
#include <cstdlib>
#include <new>
#include <vector>

namespace baselines {

template <class T>
struct Uninitialised {
  using value_type = T;
  Uninitialised() = default;
  template <class U>
  Uninitialised(const Uninitialised<U>&) noexcept {}
  T* allocate(size_t n) {
    const size_t bytes = n * sizeof(T);
    constexpr size_t huge = size_t(2) << 20;
    void* p = nullptr;
    if (bytes >= 2 * huge) {
      p = std::aligned_alloc(huge, (bytes + huge - 1) / huge * huge);
      if (p) madvise(p, (bytes + huge - 1) / huge * huge, MADV_HUGEPAGE);
    } else {
      p = std::malloc(bytes ? bytes : 1);
    }
    if (!p) throw std::bad_alloc();
    return static_cast<T*>(p);
  }
  void deallocate(T* p, size_t) noexcept { std::free(p); }
  template <class U>
  void construct(U* p) noexcept { ::new (static_cast<void*>(p)) U; }  // default-initialised: no zero fill
  template <class U, class... A>
  void construct(U* p, A&&... a) { ::new (static_cast<void*>(p)) U(static_cast<A&&>(a)...); }
  template <class U>
  bool operator==(const Uninitialised<U>&) const noexcept { return true; }
  template <class U>
  bool operator!=(const Uninitialised<U>&) const noexcept { return false; }
};

template <class T>
using Vec = std::vector<T, Uninitialised<T>>;

}  // namespace baselines
