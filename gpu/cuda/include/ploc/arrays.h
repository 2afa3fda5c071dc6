// Owning arrays. HostArray is uninitialised host storage (no zero fill: every element is written
// by a pass), which the nanobind module hands to numpy without a copy. DeviceArray is where the
// passes work: in the native backend it is a HostArray (the OpenMP "device" is the host), in the
// CUDA backend stream-ordered device memory from the build's pool (cudaMallocAsync), so repeated
// builds reuse memory without a synchronising cudaMalloc.
#pragma once

#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <new>
#include <type_traits>
#include <utility>

#include "errors.h"
#include "system.h"

PLOC_NAMESPACE_BEGIN

struct FreeDeleter {
  void operator()(void* p) const noexcept { std::free(p); }
};

// malloc'd (not new[]'d) so a block of the native backend's reuse cache can become one, and
// whoever takes the memory (numpy's capsule) frees it with std::free.
template <class T>
class HostArray {
  static_assert(std::is_trivially_copyable<T>::value, "HostArray holds plain data");

 public:
  HostArray() = default;
  explicit HostArray(size_t n) : data_(n ? allocate(n) : nullptr), size_(n) {}
  // Adopts malloc'd memory of n elements.
  HostArray(T* adopted, size_t n) : data_(adopted), size_(n) {}
  T* data() { return data_.get(); }
  const T* data() const { return data_.get(); }
  size_t size() const { return size_; }
  T& operator[](size_t i) { return data_[i]; }
  const T& operator[](size_t i) const { return data_[i]; }
  T* begin() { return data(); }
  T* end() { return data() + size_; }
  const T* begin() const { return data(); }
  const T* end() const { return data() + size_; }
  // Gives up ownership (the caller frees with std::free); used to hand memory to numpy.
  T* release() {
    size_ = 0;
    return data_.release();
  }

 private:
  static T* allocate(size_t n) {
    void* p = std::malloc(n * sizeof(T));
    if (!p) throw std::bad_alloc();
    return static_cast<T*>(p);
  }
  std::unique_ptr<T[], FreeDeleter> data_;
  size_t size_ = 0;
};

PLOC_NAMESPACE_END
