// The backend seam: the one place that says whether this translation unit is the CUDA backend or
// the native (Thrust OpenMP) backend. Everything else is written once against these names.
//
//   PLOC_CUDA   1 when nvcc compiles the CUDA backend, 0 for the native CPU build
//   PLOC_HD     marks functions both backends run per element (host and device in CUDA)
//   exec(ctx)   the Thrust execution policy of the backend: thrust::omp::par (CPU threads) or
//               thrust::cuda::par_nosync on the build's stream (no implicit synchronisation)
//
// CUDA-only code (kernels with shared memory, warp ballots, CUB device calls, the device-side
// iteration loop) sits behind `#if PLOC_CUDA` and never duplicates the per-element logic.
#pragma once

#if defined(__CUDACC__)
#define PLOC_CUDA 1
#else
#define PLOC_CUDA 0
#endif

#if PLOC_CUDA
#define PLOC_HD __host__ __device__ __forceinline__
#define PLOC_DEVICE __device__ __forceinline__
#else
#define PLOC_HD inline
#endif

#include <cstddef>
#include <cstdint>

// Each backend's symbols live in an inline namespace of their own, ploc::cuda or ploc::native:
// the two libraries define the same names with different layouts (Context, DeviceArray, every
// kernel functor), so without it a program linking both, or two Python modules loaded into one
// process with shared symbols, would break the one-definition rule. Callers write ploc::build
// and get the backend they link; a program linking both can name ploc::cuda::build and
// ploc::native::build. The CUDA library's CMake target defines PLOC_BACKEND_CUDA for itself and
// its users, so a g++ translation unit calling it (module.cpp, the example) opens the namespace
// nvcc compiled it in.
#if PLOC_CUDA || defined(PLOC_BACKEND_CUDA)
#define PLOC_NAMESPACE_BEGIN \
  namespace ploc {           \
  inline namespace cuda {
#else
#define PLOC_NAMESPACE_BEGIN \
  namespace ploc {           \
  inline namespace native {
#endif
#define PLOC_NAMESPACE_END \
  }                        \
  }

// The public API is what api.h, config.h and bvh.h declare in namespace ploc (and the arrays and
// errors they use); everything else, the passes, kernels and executors the build is made of,
// lives in ploc::detail (as CUB keeps its internals in cub::detail): free to change between
// versions, never needed by a caller.
#define PLOC_DETAIL_BEGIN \
  PLOC_NAMESPACE_BEGIN    \
  namespace detail {
#define PLOC_DETAIL_END \
  }                     \
  PLOC_NAMESPACE_END

PLOC_NAMESPACE_BEGIN
#if PLOC_CUDA
constexpr const char* kBackend = "cuda";
#else
constexpr const char* kBackend = "native";
#endif
PLOC_NAMESPACE_END
