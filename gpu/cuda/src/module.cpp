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

// The array's memory goes back to the build's cache when numpy frees it (api.h
// give_back_host_memory), so rebuilding writes into pages already mapped.
struct HeldBlock {
  void* p;
  size_t bytes;
};

template <class T>
nb::object to_numpy(ploc::HostArray<T>&& a, std::vector<size_t> shape) {
  const size_t bytes = a.size() * sizeof(T);
  T* p = a.size() ? a.release() : static_cast<T*>(std::malloc(sizeof(T)));
  nb::capsule owner(new HeldBlock{p, bytes ? bytes : sizeof(T)}, [](void* q) noexcept {
    auto* held = static_cast<HeldBlock*>(q);
    ploc::give_back_host_memory(held->p, held->bytes);
    delete held;
  });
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

using Boxes = nb::ndarray<const float, nb::shape<-1, 2, 3>, nb::c_contig, nb::device::cpu>;
template <class T>
using Column = nb::ndarray<const T, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using Rows3 = nb::ndarray<const float, nb::shape<-1, 3>, nb::c_contig, nb::device::cpu>;
using Triangles = nb::ndarray<const float, nb::shape<-1, 3, 3>, nb::c_contig, nb::device::cpu>;

// `policy` None is the default Policy (a default argument holding a bound instance would outlive
// the interpreter's clean-up, which nanobind reports as a leak).
nb::dict build(Boxes boxes, const ploc::Config& config, const ploc::Policy* policy_or_none, bool record,
               nb::object progress) {
  ploc::check(config);
  const ploc::Policy policy = policy_or_none ? *policy_or_none : ploc::Policy{};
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
  if (out.binary.ranges.size()) d["binary_ranges"] = to_numpy(std::move(out.binary.ranges), {2, m});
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
  out.timings.visit([&](const char* step, double ms) { t[step] = ms; });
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

nb::dict bench(Boxes boxes, const ploc::Config& config, int repeats, const ploc::Policy* policy_or_none) {
  const ploc::Policy policy = policy_or_none ? *policy_or_none : ploc::Policy{};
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

#if !PLOC_BACKEND_CUDA
nb::dict window_bench(Boxes boxes, const ploc::Config& config, int32_t clusters, int repeats,
                      const ploc::Policy* policy_or_none) {
  const ploc::Policy policy = policy_or_none ? *policy_or_none : ploc::Policy{};
  ploc::WindowBenchResult r;
  {
    nb::gil_scoped_release released;
    r = ploc::window_bench(boxes.data(), boxes.shape(0), config, clusters, repeats, policy);
  }
  nb::dict d;
  d["milliseconds"] = r.milliseconds;
  d["nn"] = r.nn;
  d["radius"] = r.radius;
  d["tile"] = std::string(r.tile);
  return d;
}

nb::dict vector_pipes() {
  ploc::VectorPipes p;
  {
    nb::gil_scoped_release released;
    p = ploc::vector_pipes();
  }
  nb::dict d;
  d["clock_ghz"] = p.clock_ghz;
  d["max_per_cycle"] = p.max_per_cycle;
  d["add_per_cycle"] = p.add_per_cycle;
  d["mul_per_cycle"] = p.mul_per_cycle;
  d["max_add_per_cycle"] = p.max_add_per_cycle;
  d["max_mul_per_cycle"] = p.max_mul_per_cycle;
  return d;
}
#endif

// ploc::Config as one Python class whose attributes are ploc.reference.spec.config.Config's,
// spelled as Python spells them (enum values as strings, leaves "adaptive" or a size), every
// field bound from config_schema.h's list: the wrapper copies a Config field by field (native.py,
// cxx_config). A setter refuses what the field cannot hold (a value of another type, an integer
// beyond int32, a float that is not positive and finite in float32) with config.py's words and
// the value as Python's repr writes it; an integer out of the field's range is held, and refused
// by check() and by every build (config.h), so the C++ API's own check stays reachable.
std::string shown(nb::handle v) { return nb::cast<std::string>(nb::repr(v)); }
bool is_int(nb::handle v) { return PyLong_Check(v.ptr()) && !PyBool_Check(v.ptr()); }

// Every setter takes any Python value, None included, and refuses what is not the field's.
const auto kAnyValue = nb::for_setter(nb::arg("value").none());

template <class Refuse>
int64_t int_of(nb::handle v, Refuse refuse) {
  if (!is_int(v)) refuse(shown(v));
  int overflow = 0;
  const long long x = PyLong_AsLongLongAndOverflow(v.ptr(), &overflow);
  if (overflow || (x == -1 && PyErr_Occurred())) {
    PyErr_Clear();
    refuse(shown(v));
  }
  return x;
}

template <class Refuse>
double float_of(nb::handle v, Refuse refuse) {
  if (!is_int(v) && !PyFloat_Check(v.ptr())) refuse(shown(v));
  const double x = PyFloat_AsDouble(v.ptr());  // an int too large for a double raises: refused
  if (x == -1.0 && PyErr_Occurred()) {
    PyErr_Clear();
    refuse(shown(v));
  }
  return x;
}

#define PLOC_BIND_INT(name)                                                               \
  config.def_prop_rw(                                                                      \
      #name, [](const ploc::Config& c) { return c.name; },                               \
      [](ploc::Config& c, nb::handle v) {                                                  \
        const int64_t x = int_of(v, ploc::refuse_##name);                                  \
        if (x < INT32_MIN || x > INT32_MAX) ploc::refuse_##name(shown(v));                 \
        c.name = static_cast<int32_t>(x); /* a value out of range is check()'s to refuse */ \
      }, kAnyValue);
#define PLOC_BIND_CHOICE(name) PLOC_BIND_INT(name)
#define PLOC_BIND_FLOAT32(name)                                                           \
  config.def_prop_rw(                                                                      \
      #name, [](const ploc::Config& c) { return c.name; },                               \
      [](ploc::Config& c, nb::handle v) {                                                  \
        const double x = float_of(v, ploc::refuse_##name);                                 \
        if (!ploc::valid_##name(x)) ploc::refuse_##name(shown(v));                         \
        c.name = static_cast<float>(x); /* rounded to nearest, as np.float32(config.name) */ \
      }, kAnyValue);
#define PLOC_BIND_BOOL(name)                                                              \
  config.def_prop_rw(                                                                      \
      #name, [](const ploc::Config& c) { return c.name; },                               \
      [](ploc::Config& c, nb::handle v) {                                                  \
        if (!PyBool_Check(v.ptr())) ploc::refuse_##name(shown(v));                         \
        c.name = v.ptr() == Py_True;                                                       \
      }, kAnyValue);
#define PLOC_BIND_ENUM(name)                                                              \
  config.def_prop_rw(                                                                      \
      #name, [](const ploc::Config& c) { return std::string(ploc::to_string(c.name)); }, \
      [](ploc::Config& c, nb::handle v) {                                                  \
        if (!PyUnicode_Check(v.ptr())) ploc::refuse_##name(shown(v));                      \
        c.name = ploc::parse<decltype(c.name)>(nb::cast<std::string>(v), shown(v));        \
      }, kAnyValue);
#define PLOC_BIND_LEAVES(name) /* config.normalise_leaves: str(value).strip().lower() */  \
  config.def_prop_rw(                                                                      \
      #name, [](const ploc::Config& c) { return ploc::leaves_to_string(c.name); },       \
      [](ploc::Config& c, nb::handle v) {                                                  \
        const nb::object text = nb::str(v).attr("strip")().attr("lower")();                \
        c.name = ploc::parse_leaves(nb::cast<std::string>(text), shown(v));                \
      }, kAnyValue);
#define PLOC_BIND_FIELD(name, kind) PLOC_BIND_##kind(name)

// Config(radius=14, ties='robust', ...) as Python's dataclass repr writes it.
#define PLOC_REPR_INT(name) ploc::repr_int(c.name)
#define PLOC_REPR_CHOICE(name) ploc::repr_int(c.name)
#define PLOC_REPR_FLOAT32(name) ploc::repr_float(c.name)
#define PLOC_REPR_BOOL(name) ploc::repr_bool(c.name)
#define PLOC_REPR_ENUM(name) ploc::repr_str(ploc::to_string(c.name))
#define PLOC_REPR_LEAVES(name) ploc::repr_str(ploc::leaves_to_string(c.name))
#define PLOC_REPR_FIELD(name, kind) parts.push_back(#name "=" + PLOC_REPR_##kind(name));

void bind_config(nb::module_& m) {
  nb::class_<ploc::Config> config(m, "Config", "ploc::Config: the fields of ploc.reference.spec.config.Config");
  config.def(nb::init<>())
      .def("check", [](const ploc::Config& c) { ploc::check(c); }, "ValueError where config.py would raise")
      .def("__repr__", [](const ploc::Config& c) {
        std::vector<std::string> parts;
        PLOC_CONFIG_FIELDS(PLOC_REPR_FIELD)
        std::string out = "Config(";
        for (size_t i = 0; i < parts.size(); ++i) out += (i ? ", " : "") + parts[i];
        return out + ")";
      });
  PLOC_CONFIG_FIELDS(PLOC_BIND_FIELD)
  nb::list fields;
  for (const char* name : ploc::kConfigFields) fields.append(name);
  config.attr("FIELDS") = nb::tuple(fields);
  m.attr("GROW_WARMUP") = ploc::kGrowWarmup;
  m.attr("MAX_PRIMITIVES") = ploc::kMaxPrimitives;

  nb::class_<ploc::Policy>(m, "Policy", "ploc::Policy: speed only, no value changes a bit of the tree")
      .def(nb::init<>())
      .def_rw("search_tile", &ploc::Policy::search_tile)
      .def_rw("window_search", &ploc::Policy::window_search)
      .def_rw("iterations_per_sync", &ploc::Policy::iterations_per_sync)
      .def_rw("stage_timings", &ploc::Policy::stage_timings)
      .def_rw("binary_ranges", &ploc::Policy::binary_ranges)
      .def_rw("parallel_threshold", &ploc::Policy::parallel_threshold)
      .def_rw("memory_limit_bytes", &ploc::Policy::memory_limit_bytes)
      .def_rw("sync_check", &ploc::Policy::sync_check);
}

}  // namespace

NB_MODULE(PLOC_MODULE, m) {
  m.doc() = "PLOC (Meister and Bittner 2018) on CCCL: bit-exact with reference/spec/sequential.py";
  static nb::exception<ploc::DeviceError> device_error(m, "DeviceError", PyExc_RuntimeError);
  nb::register_exception_translator([](const std::exception_ptr& p, void*) {
    try {
      std::rethrow_exception(p);
    } catch (const ploc::OutOfMemory& e) {
      PyErr_SetString(PyExc_MemoryError, e.what());
    }
  });
  m.attr("backend") = ploc::backend_name();
  ploc::warm_up();  // the worker threads start now, not in the first build (api.h)
  bind_config(m);
  m.def("unavailable_reason", &ploc::unavailable_reason,
        "'' when this backend can run here, else why not (e.g. no CUDA device)");
  m.def("device_description", &ploc::device_description);
  m.def("working_memory_bytes", &ploc::working_memory_bytes,
        "bytes this thread's builds hold now (0 between builds, also after a failed one)");
  m.def("device_bandwidth_gbs", &ploc::device_bandwidth_gbs);
  m.def("build", &build, "boxes"_a, "config"_a, nb::arg("policy").none() = nb::none(), "record"_a = false,
        "progress"_a = nb::none(), "Build the BVH of (N, 2, 3) float32 boxes with one Config and one Policy.");
  m.def("trace_rays", &trace_rays, "lo"_a, "hi"_a, "left"_a, "right"_a, "first"_a, "count"_a, "prims"_a,
        "triangles"_a, "origins"_a, "directions"_a, "t_max"_a,
        "Closest hits of rays against a canonical BVH over (N, 3, 3) triangles (watertight test).");
  m.def("bench", &bench, "boxes"_a, "config"_a, "repeats"_a, nb::arg("policy").none() = nb::none(),
        "Time `repeats` builds (device events on CUDA, trees left on the device).");
#if !PLOC_BACKEND_CUDA
  m.def("window_bench", &window_bench, "boxes"_a, "config"_a, "clusters"_a, "repeats"_a,
        nb::arg("policy").none() = nb::none(),
        "Time the window search's tile on one thread over the first `clusters` clusters of the first iteration.");
  m.def("vector_pipes", &vector_pipes, "This core's clock and its 8-float vector instructions a cycle, by kind.");
#endif
}
