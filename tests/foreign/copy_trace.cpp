// Re-write a trace through ploc_trace.h: the arrays come from a folder of .npy files (one per
// array, '/' in a name spelled '__'), the per-iteration ones are fed back one iteration at a
// time, nodes/lo in chunks (begin_array/append/end_array), the Config and meta from meta.json
// entries given as files. The test compares the result with the trace the folder came from.
//
//   copy_trace DIR OUT.trace
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#define PLOC_TRACE_C_API
#include "ploc_trace.h"

struct Npy {
  std::string dtype;
  std::vector<uint64_t> shape;
  std::vector<char> data;
  uint64_t count() const { uint64_t c = 1; for (uint64_t d : shape) c *= d; return c; }
  template <class T> const T* as() const { return reinterpret_cast<const T*>(data.data()); }
};

static bool read_npy(const std::string& path, Npy& out) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return false;
  char magic[10];
  if (std::fread(magic, 1, 10, f) != 10) throw std::runtime_error("short " + path);
  size_t len = static_cast<unsigned char>(magic[8]) | (static_cast<unsigned char>(magic[9]) << 8);
  std::string h(len, ' ');
  if (std::fread(&h[0], 1, len, f) != len) throw std::runtime_error("short header " + path);
  size_t d = h.find("'descr': '") + 10;
  out.dtype = h.substr(d, 3);
  size_t s = h.find("'shape': (") + 10;
  std::string dims = h.substr(s, h.find(')', s) - s);
  std::stringstream ss(dims);
  std::string part;
  out.shape.clear();
  while (std::getline(ss, part, ',')) if (part.find_first_not_of(' ') != std::string::npos) out.shape.push_back(std::stoull(part));
  out.data.resize(out.count() * static_cast<size_t>(out.dtype[2] - '0'));
  if (!out.data.empty() && std::fread(out.data.data(), 1, out.data.size(), f) != out.data.size()) throw std::runtime_error("short data " + path);
  std::fclose(f);
  return true;
}

static std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

int main(int argc, char** argv) {
  if (argc != 3) { std::fprintf(stderr, "usage: copy_trace DIR OUT.trace\n"); return 2; }
  std::string dir = argv[1];
  try {
    Npy order;
    read_npy(dir + "/sort__order.npy", order);
    ploc_trace::Writer w(argv[2], order.count());
    for (const char* key : {"execution", "created_by", "digest"}) w.meta_string(key, slurp(dir + "/meta_" + key + ".txt"));
    w.meta_raw("config", slurp(dir + "/meta_config.json"));
    for (const ploc_trace::ArraySpec& spec : ploc_trace::kArrays) {
      std::string name = spec.name;
      if (name.rfind("iterations/", 0) == 0) continue;
      std::string file = name;
      file.replace(file.find('/'), 1, "__");
      Npy a;
      if (!read_npy(dir + "/" + file + ".npy", a)) continue;
      uint64_t rows = a.shape[0];
      if (name == "nodes/lo") {  // in chunks of 7 rows, as from a GPU buffer copied in pieces
        w.begin_array<float>(name, a.shape);
        for (uint64_t r = 0; r < rows; r += 7) w.append(a.as<float>() + 3 * r, 3 * std::min<uint64_t>(7, rows - r));
        w.end_array();
      } else if (a.dtype == "<f4" && a.shape.size() == 3) {
        w.begin_array<float>(name, a.shape);
        w.append(a.as<float>(), a.count());
        w.end_array();
      } else if (a.dtype == "<f4") {
        a.shape.size() == 2 ? w.array(name, a.as<float>(), {rows, a.shape[1]}) : w.array(name, a.as<float>(), {rows});
      } else if (a.dtype == "<i4") {
        w.array(name, a.as<int32_t>(), {rows});
      } else if (a.dtype == "<u8") {
        w.array(name, a.as<uint64_t>(), {rows});
      } else if (a.dtype == "|u1") {
        w.array(name, a.as<uint8_t>(), {rows});
      }
    }
    Npy off, f[5];
    read_npy(dir + "/iterations__offsets.npy", off);
    const char* names[5] = {"clusters", "nn", "distance", "new_node", "next_position"};
    for (int i = 0; i < 5; ++i) read_npy(dir + "/iterations__" + names[i] + ".npy", f[i]);
    for (uint64_t k = 0; k + 1 < off.count(); ++k) {
      int64_t a = off.as<int64_t>()[k], b = off.as<int64_t>()[k + 1];
      w.iteration(b - a, f[0].as<int32_t>() + a, f[1].as<int32_t>() + a, f[2].as<float>() + a, f[3].as<int32_t>() + a,
                  f[4].as<int32_t>() + a);
    }
    w.finish();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "copy_trace: %s\n", e.what());
    return 1;
  }
  // The C ABI: a two-primitive trace holding only sort/order and one iteration's nn.
  ploc_trace_writer* c = ploc_trace_open((std::string(argv[2]) + ".c.trace").c_str(), 2);
  int32_t order2[2] = {1, 0}, nn2[2] = {1, 0};
  if (!c || ploc_trace_array_i32(c, "sort/order", order2, 2, 0) || ploc_trace_iteration(c, 2, nullptr, nn2, nullptr, nullptr, nullptr) ||
      ploc_trace_array_i32(c, "sort/wrong", order2, 2, 0) == 0) {
    std::fprintf(stderr, "copy_trace: C ABI: %s\n", ploc_trace_error());
    return 1;
  }
  std::fprintf(stderr, "C ABI refused: %s\n", ploc_trace_error());
  if (ploc_trace_array_i32(c, "nodes/left", order2, 2, 0) == 0) return 1;  // M = 3 nodes for 2 primitives
  std::fprintf(stderr, "C ABI refused: %s\n", ploc_trace_error());
  if (ploc_trace_finish(c)) { std::fprintf(stderr, "copy_trace: C ABI: %s\n", ploc_trace_error()); return 1; }
  return 0;
}
