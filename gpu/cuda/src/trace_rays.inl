// Ray traversal entry point, compiled into both backends (device/traverse.h does the work).
#include <thrust/for_each.h>
#include <thrust/iterator/counting_iterator.h>

#include "ploc/api.h"
#include "ploc/device/context.h"
#include "ploc/device/traverse.h"

PLOC_NAMESPACE_BEGIN
using namespace detail;  // the passes (include/ploc/device, block, native)
namespace {

// Input arrays in the backend's memory: the host array itself on the native backend (no copy),
// a device copy on CUDA.
template <class T>
struct Staged {
  const T* ptr;
#if PLOC_CUDA
  DeviceArray<T> copy;
  Staged(Context& ctx, const T* host, size_t n, const char* what) : copy(n, ctx, what) {
    upload(ctx, copy.data(), host, n);
    ptr = copy.data();
  }
#else
  Staged(Context&, const T* host, size_t, const char*) : ptr(host) {}
#endif
};

}  // namespace

Hits trace_rays(const BvhView& bvh, const float* triangles, size_t triangle_count, const float* origins,
                const float* directions, size_t ray_count, float t_max) {
  Context& ctx = context();
  const size_t m = bvh.node_count;
  // traversal.PAD of the root box's magnitude (FLT_MIN for an all-zero scene).
  float magnitude = 1.17549435e-38f;
  for (int a = 0; a < 3 && m > 0; ++a) {
    magnitude = std::fabs(bvh.lo[a]) > magnitude ? std::fabs(bvh.lo[a]) : magnitude;
    magnitude = std::fabs(bvh.hi[a]) > magnitude ? std::fabs(bvh.hi[a]) : magnitude;
  }
  const double pad = std::ldexp(1.0, -18) * static_cast<double>(magnitude);
  Staged<float> lo(ctx, bvh.lo, 3 * m, "BVH boxes"), hi(ctx, bvh.hi, 3 * m, "BVH boxes");
  Staged<int32_t> left(ctx, bvh.left, m, "BVH children"), right(ctx, bvh.right, m, "BVH children");
  Staged<int32_t> first(ctx, bvh.first, m, "BVH leaf ranges"), count(ctx, bvh.count, m, "BVH leaf ranges");
  Staged<int32_t> prims(ctx, bvh.prims, bvh.prim_count, "BVH primitives");
  Staged<float> tris(ctx, triangles, 9 * triangle_count, "triangles");
  Staged<float> org(ctx, origins, 3 * ray_count, "ray origins"), dir(ctx, directions, 3 * ray_count, "ray directions");
  DeviceArray<float> t(ray_count, ctx, "hit distances");
  DeviceArray<int32_t> prim(ray_count, ctx, "hit primitives"), visits(ray_count, ctx, "node visits"),
      tests(ray_count, ctx, "triangle tests");
  // A ray costs about a hundred box tests: weigh it so for the native threshold.
  for_each_index(ctx, "tracing rays", 0, static_cast<int64_t>(ray_count),
                 TraverseRays{lo.ptr, hi.ptr, left.ptr, right.ptr, first.ptr, count.ptr, prims.ptr, tris.ptr, org.ptr,
                              dir.ptr, t_max, pad, t.data(), prim.data(), visits.data(), tests.data()},
                 64, static_cast<int64_t>(ray_count) * 100);
  ctx.synchronize("tracing rays");
  Hits hits;
  hits.t = t.to_host();
  hits.prim = prim.to_host();
  hits.node_visits = visits.to_host();
  hits.prim_tests = tests.to_host();
  for (size_t i = 0; i < ray_count; ++i)
    if (hits.prim_tests[i] < 0)
      throw std::invalid_argument("the BVH is deeper than the traversal stack (" + std::to_string(kTraversalStack) +
                                  " levels) at ray " + std::to_string(i));
  return hits;
}

PLOC_NAMESPACE_END
