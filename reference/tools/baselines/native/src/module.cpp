// _ploc_baselines: LBVH, HLBVH and ATRBVH in C++ (OpenMP), for scenes the numpy baselines are
// too slow for. Each returns the canonical binary tree and, when a leaf policy is given, the
// collapsed one, array for array what reference/tools/baselines/lbvh.py, hlbvh.py and atrbvh.py return
// (tests/test_baselines_native.py compares the digests). native/__init__.py is the Python face.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <chrono>
#include <string>
#include <utility>
#include <vector>

#include "atrbvh.h"
#include "canonical.h"
#include "hierarchy.h"
#include "hlbvh.h"

namespace nb = nanobind;
using namespace nb::literals;
using namespace baselines;

namespace {

using BoxArray = nb::ndarray<const float, nb::shape<-1, 2, 3>, nb::c_contig, nb::device::cpu>;

template <class T>
nb::object to_numpy(Vec<T>&& v, std::vector<size_t> shape) {
  auto* held = new Vec<T>(std::move(v));
  if (held->empty()) held->reserve(1);
  nb::capsule owner(held, [](void* q) noexcept { delete static_cast<Vec<T>*>(q); });
  return nb::cast(nb::ndarray<nb::numpy, T>(held->data(), shape.size(), shape.data(), owner));
}

nb::dict arrays(Tree&& t) {
  const size_t m = t.left.size(), n = t.prims.size();
  nb::dict d;
  d["lo"] = to_numpy(std::move(t.lo), {m, 3});
  d["hi"] = to_numpy(std::move(t.hi), {m, 3});
  d["left"] = to_numpy(std::move(t.left), {m});
  d["right"] = to_numpy(std::move(t.right), {m});
  d["first"] = to_numpy(std::move(t.first), {m});
  d["count"] = to_numpy(std::move(t.count), {m});
  d["prims"] = to_numpy(std::move(t.prims), {n});
  return d;
}

struct Leaves {  // Config.leaves: collapse or not, the cap (<= 0: adaptive), the SAH constants
  bool collapses;
  int max_leaf;
  float c_t, c_i;
};

struct Output {
  Tree binary, final;
  bool collapsed = false;
  int exponent = 0;
  int64_t extra = 0;
  std::vector<std::pair<std::string, double>> stages;  // (stage, seconds) in build order
  std::chrono::steady_clock::time_point mark = std::chrono::steady_clock::now();
  void lap(const char* stage) {
    const auto now = std::chrono::steady_clock::now();
    stages.emplace_back(stage, std::chrono::duration<double>(now - mark).count());
    mark = now;
  }
};

// The shared end of every builder: canonical numbering, exact boxes, then the collapse.
void finish(Output& out, const Hierarchy& h, const Vec<i32>& left, const Vec<i32>& right, i32 root,
            const Boxes& boxes, const Leaves& leaves) {
  out.binary = canonical_binary(left, right, h.order, root, boxes);
  out.exponent = h.exponent;
  out.lap("canonical");
  if (leaves.collapses) {
    out.final = collapse(out.binary, h.scale, leaves.c_t, leaves.c_i, leaves.max_leaf);
    out.collapsed = true;
    out.lap("collapse");
  }
}

nb::tuple result(Output&& out) {
  nb::object final = out.collapsed ? nb::object(arrays(std::move(out.final))) : nb::none();
  nb::dict stages;
  for (const auto& [stage, seconds] : out.stages) stages[stage.c_str()] = seconds;
  return nb::make_tuple(arrays(std::move(out.binary)), final, out.exponent, out.extra, stages);
}

Boxes view(const BoxArray& b) {
  if (b.shape(0) < 2) throw nb::value_error("the native baselines need at least 2 primitives");
  return Boxes{b.data(), static_cast<int64_t>(b.shape(0))};
}

nb::tuple build_lbvh(BoxArray b, int morton_bits, Leaves leaves) {
  const Boxes boxes = view(b);
  Output out;
  {
    nb::gil_scoped_release unlocked;
    Hierarchy h = radix_hierarchy(boxes, morton_bits, out.stages);
    out.mark = std::chrono::steady_clock::now();
    finish(out, h, h.left, h.right, 0, boxes, leaves);
  }
  return result(std::move(out));
}

nb::tuple build_hlbvh(BoxArray b, int morton_bits, int top_bits, Leaves leaves) {
  const Boxes boxes = view(b);
  Output out;
  {
    nb::gil_scoped_release unlocked;
    Hierarchy h = radix_hierarchy(boxes, morton_bits, out.stages);
    out.mark = std::chrono::steady_clock::now();
    HlbvhTree t = hlbvh(h, top_bits, morton_bits);
    out.lap("binned SAH top");
    out.extra = t.clusters;
    finish(out, h, t.left, t.right, t.root, boxes, leaves);
  }
  return result(std::move(out));
}

nb::tuple build_atrbvh(BoxArray b, int morton_bits, int treelet_size, int passes, Leaves leaves) {
  const Boxes boxes = view(b);
  Output out;
  {
    nb::gil_scoped_release unlocked;
    Hierarchy h = radix_hierarchy(boxes, morton_bits, out.stages);
    out.mark = std::chrono::steady_clock::now();
    AtrbvhTree t = atrbvh(h, treelet_size, passes, leaves.c_t, leaves.c_i);
    out.lap("treelet restructuring");
    out.extra = t.restructured;
    finish(out, h, t.left, t.right, 0, boxes, leaves);
  }
  return result(std::move(out));
}

Leaves leaves_of(bool collapses, int max_leaf, float c_t, float c_i) { return Leaves{collapses, max_leaf, c_t, c_i}; }

}  // namespace

NB_MODULE(_ploc_baselines, m) {
  m.doc() = "LBVH, HLBVH and ATRBVH in C++: the numpy baselines' trees, bit for bit";
  m.def(
      "lbvh",
      [](BoxArray b, int morton_bits, bool collapses, int max_leaf, float c_t, float c_i) {
        return build_lbvh(b, morton_bits, leaves_of(collapses, max_leaf, c_t, c_i));
      },
      "boxes"_a, "morton_bits"_a, "collapses"_a, "max_leaf"_a, "c_t"_a, "c_i"_a);
  m.def(
      "hlbvh",
      [](BoxArray b, int morton_bits, int top_bits, bool collapses, int max_leaf, float c_t, float c_i) {
        return build_hlbvh(b, morton_bits, top_bits, leaves_of(collapses, max_leaf, c_t, c_i));
      },
      "boxes"_a, "morton_bits"_a, "top_bits"_a, "collapses"_a, "max_leaf"_a, "c_t"_a, "c_i"_a);
  m.def(
      "atrbvh",
      [](BoxArray b, int morton_bits, int treelet_size, int passes, bool collapses, int max_leaf, float c_t,
         float c_i) {
        return build_atrbvh(b, morton_bits, treelet_size, passes, leaves_of(collapses, max_leaf, c_t, c_i));
      },
      "boxes"_a, "morton_bits"_a, "treelet_size"_a, "passes"_a, "collapses"_a, "max_leaf"_a, "c_t"_a, "c_i"_a);
}
