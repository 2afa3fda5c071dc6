// The nanobind module over the C++ API: numpy arrays in, numpy arrays out (no copies of the
// results: each HostArray's memory is handed to numpy with a capsule that frees it).
// Compiled once per backend: _ploc_native links ploc_native, _ploc_cuda links ploc_cuda.
// gpu/cuda/native.py is the Python face (validation with the reference's messages, the trace).
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#include "ploc/api.h"
#include "ploc/errors.h"

namespace nb = nanobind;
using namespace nb::literals;

#ifndef PLOC_MODULE
#error "PLOC_MODULE names the module (_ploc_native or _ploc_cuda)"
#endif

namespace {

template <class T>
nb::object to_numpy(ploc::HostArray<T>&& a, std::vector<size_t> shape) {
  T* p = a.size() ? a.release() : static_cast<T*>(std::malloc(sizeof(T)));
  nb::capsule owner(p, [](void* q) noexcept { std::free(q); });
  return nb::cast(nb::ndarray<nb::numpy, T>(p, shape.size(), shape.data(), owner));
}

template <class T>
nb::object vector_to_numpy(std::vector<T>&& v) {
  auto* held = new std::vector<T>(std::move(v));
  if (held->empty()) held->reserve(1);
  nb::capsule owner(held, [](void* q) noexcept { delete static_cast<std::vector<T>*>(q); });
  const size_t shape[1] = {held->size()};
  return nb::cast(nb::ndarray<nb::numpy, T>(held->data(), 1, shape, owner));
}

template <class T>
nb::object copy_to_numpy(const T* src, size_t n) {
  ploc::HostArray<T> a(n);
  for (size_t i = 0; i < n; ++i) a[i] = src[i];
  return to_numpy(std::move(a), {n});
}

ploc::Config make_config(int radius, const std::string& ties, int max_leaf_size, int morton_bits, double c_t,
                         double c_i, int grow_warmup = 0, bool morton_extended = false,
                         const std::string& morton_axes = "all") {
  ploc::Config c;
  c.grow_warmup = grow_warmup;
  c.morton_extended = morton_extended;
  if (morton_axes == "nonflat")
    c.morton_nonflat = true;
  else if (morton_axes != "all")
    throw std::invalid_argument("morton_axes must be one of all, nonflat, got '" + morton_axes + "'");
  c.radius = radius;
  if (ties == "robust")
    c.ties = ploc::Ties::robust;
  else if (ties == "paper")
    c.ties = ploc::Ties::paper;
  else
    throw std::invalid_argument("ties must be one of robust, paper, got '" + ties + "'");
  c.max_leaf_size = max_leaf_size;
  c.morton_bits = morton_bits;
  c.c_t = static_cast<float>(c_t);  // rounds to nearest, as np.float32(config.c_t) does
  c.c_i = static_cast<float>(c_i);
  ploc::check(c);
  return c;
}

using Boxes = nb::ndarray<const float, nb::shape<-1, 2, 3>, nb::c_contig, nb::device::cpu>;
template <class T>
using Column = nb::ndarray<const T, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using Rows3 = nb::ndarray<const float, nb::shape<-1, 3>, nb::c_contig, nb::device::cpu>;
using Triangles = nb::ndarray<const float, nb::shape<-1, 3, 3>, nb::c_contig, nb::device::cpu>;

nb::dict build(Boxes boxes, int radius, const std::string& ties, int max_leaf_size, int morton_bits, double c_t,
               double c_i, bool record, nb::object progress, int search_tile, bool window_search,
               size_t memory_limit, int64_t parallel_threshold, int grow_warmup, bool morton_extended,
               const std::string& morton_axes) {
  const ploc::Config config =
      make_config(radius, ties, max_leaf_size, morton_bits, c_t, c_i, grow_warmup, morton_extended, morton_axes);
  ploc::Policy policy;
  policy.search_tile = search_tile;
  policy.window_search = window_search;
  policy.memory_limit_bytes = memory_limit;
  if (parallel_threshold >= 0) policy.parallel_threshold = parallel_threshold;
  const size_t n = boxes.shape(0);
  ploc::Trace trace;
  ploc::Progress report;
  if (!progress.is_none())
    report = [progress](int64_t clusters) {
      nb::gil_scoped_acquire gil;
      progress(clusters);
    };
  ploc::BuildOutput out;
  {
    nb::gil_scoped_release released;
    out = ploc::build_full(boxes.data(), n, config, policy, record ? &trace : nullptr, report);
  }
  const size_t m = out.binary.left.size();
  nb::dict d;
  d["binary_lo"] = to_numpy(std::move(out.binary.lo), {m, 3});
  d["binary_hi"] = to_numpy(std::move(out.binary.hi), {m, 3});
  d["binary_left"] = to_numpy(std::move(out.binary.left), {m});
  d["binary_right"] = to_numpy(std::move(out.binary.right), {m});
  d["order"] = to_numpy(std::move(out.binary.order), {n});
  if (out.collapsed) {
    const size_t k = out.bvh.left.size();
    d["lo"] = to_numpy(std::move(out.bvh.lo), {k, 3});
    d["hi"] = to_numpy(std::move(out.bvh.hi), {k, 3});
    d["left"] = to_numpy(std::move(out.bvh.left), {k});
    d["right"] = to_numpy(std::move(out.bvh.right), {k});
    d["first"] = to_numpy(std::move(out.bvh.first), {k});
    d["count"] = to_numpy(std::move(out.bvh.count), {k});
    d["prims"] = to_numpy(std::move(out.bvh.prims), {n});
  }
  d["iterations"] = out.iterations;
  d["frame_exponent"] = out.frame_exponent;
  d["peak_device_bytes"] = out.peak_device_bytes;
  d["batch_begin"] = out.batch_begin;
  nb::dict t;
  t["morton"] = out.timings.morton;
  t["sort"] = out.timings.sort;
  t["clustering"] = out.timings.clustering;
  t["collapse"] = out.timings.collapse;
  t["download"] = out.timings.download;
  t["total"] = out.timings.total;
  d["timings_ms"] = t;
  if (record) {
    nb::dict r;
    r["frame_exponent"] = trace.frame_exponent;
    r["frame_lo"] = copy_to_numpy(trace.frame.lo, 3);
    r["frame_hi"] = copy_to_numpy(trace.frame.hi, 3);
    r["frame_scale"] = copy_to_numpy(trace.frame.scale, 3);
    r["codes"] = to_numpy(std::move(trace.codes), {n});
    r["offsets"] = vector_to_numpy(std::move(trace.offsets));
    r["clusters"] = vector_to_numpy(std::move(trace.clusters));
    r["nn"] = vector_to_numpy(std::move(trace.nn));
    r["distance"] = vector_to_numpy(std::move(trace.distance));
    r["new_node"] = vector_to_numpy(std::move(trace.new_node));
    r["next_position"] = vector_to_numpy(std::move(trace.next_position));
    if (out.collapsed) {
      r["primitives"] = to_numpy(std::move(trace.primitives), {m});
      r["area"] = to_numpy(std::move(trace.area), {m});
      r["cost_leaf"] = to_numpy(std::move(trace.cost_leaf), {m});
      r["cost_interior"] = to_numpy(std::move(trace.cost_interior), {m});
      r["cost"] = to_numpy(std::move(trace.cost), {m});
      r["collapsible"] = to_numpy(std::move(trace.collapsible), {m});
      r["state"] = to_numpy(std::move(trace.state), {m});
      r["new_id"] = to_numpy(std::move(trace.new_id), {m});
    }
    d["trace"] = r;
  }
  return d;
}

nb::dict trace_rays(Rows3 lo, Rows3 hi, Column<int32_t> left, Column<int32_t> right, Column<int32_t> first,
                    Column<int32_t> count, Column<int32_t> prims, Triangles triangles, Rows3 origins,
                    Rows3 directions, float t_max) {
  const ploc::BvhView view{lo.data(),    hi.data(),    left.data(),  right.data(), first.data(),
                           count.data(), prims.data(), left.shape(0), prims.shape(0)};
  const size_t rays = origins.shape(0);
  ploc::Hits hits;
  {
    nb::gil_scoped_release released;
    hits = ploc::trace_rays(view, triangles.data(), triangles.shape(0), origins.data(), directions.data(), rays,
                            t_max);
  }
  nb::dict d;
  d["t"] = to_numpy(std::move(hits.t), {rays});
  d["prim"] = to_numpy(std::move(hits.prim), {rays});
  d["node_visits"] = to_numpy(std::move(hits.node_visits), {rays});
  d["prim_tests"] = to_numpy(std::move(hits.prim_tests), {rays});
  return d;
}

nb::dict bench(Boxes boxes, int radius, const std::string& ties, int max_leaf_size, int morton_bits, double c_t,
               double c_i, int repeats, int64_t parallel_threshold) {
  const ploc::Config config = make_config(radius, ties, max_leaf_size, morton_bits, c_t, c_i);
  ploc::Policy policy;
  if (parallel_threshold >= 0) policy.parallel_threshold = parallel_threshold;
  ploc::BenchResult r;
  {
    nb::gil_scoped_release released;
    r = ploc::bench(boxes.data(), boxes.shape(0), config, repeats, policy);
  }
  nb::dict d;
  d["milliseconds"] = r.milliseconds;
  d["peak_device_bytes"] = r.peak_device_bytes;
  d["iterations"] = r.iterations;
  d["batch_begin"] = r.batch_begin;
  return d;
}

}  // namespace

NB_MODULE(PLOC_MODULE, m) {
  m.doc() = "PLOC (Meister and Bittner 2018) on CCCL: bit-exact with reference/sequential.py";
  static nb::exception<ploc::DeviceError> device_error(m, "DeviceError", PyExc_RuntimeError);
  nb::register_exception_translator([](const std::exception_ptr& p, void*) {
    try {
      std::rethrow_exception(p);
    } catch (const ploc::OutOfMemory& e) {
      PyErr_SetString(PyExc_MemoryError, e.what());
    }
  });
  m.attr("backend") = ploc::backend_name();
  m.def("unavailable_reason", &ploc::unavailable_reason,
        "'' when this backend can run here, else why not (e.g. no CUDA device)");
  m.def("device_description", &ploc::device_description);
  m.def("working_memory_bytes", &ploc::working_memory_bytes,
        "bytes this thread's builds hold now (0 between builds, also after a failed one)");
  m.def("device_bandwidth_gbs", &ploc::device_bandwidth_gbs);
  m.def("build", &build, "boxes"_a, "radius"_a, "ties"_a, "max_leaf_size"_a, "morton_bits"_a, "c_t"_a, "c_i"_a,
        "record"_a = false, "progress"_a = nb::none(), "search_tile"_a = 256, "window_search"_a = true, "memory_limit"_a = 0,
        "parallel_threshold"_a = -1, "grow_warmup"_a = 0, "morton_extended"_a = false, "morton_axes"_a = "all",
        "Build the BVH of (N, 2, 3) float32 boxes; max_leaf_size 1 = binary, 0 = adaptive, k = fixed cap.");
  m.def("trace_rays", &trace_rays, "lo"_a, "hi"_a, "left"_a, "right"_a, "first"_a, "count"_a, "prims"_a,
        "triangles"_a, "origins"_a, "directions"_a, "t_max"_a,
        "Closest hits of rays against a canonical BVH over (N, 3, 3) triangles (watertight test).");
  m.def("bench", &bench, "boxes"_a, "radius"_a, "ties"_a, "max_leaf_size"_a, "morton_bits"_a, "c_t"_a, "c_i"_a,
        "repeats"_a, "parallel_threshold"_a = -1, "Time `repeats` builds (device events on CUDA, trees left on the device).");
}
