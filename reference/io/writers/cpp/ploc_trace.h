// ploc_trace.h: write a PLOC trace (PLOC Lab's trace format, docs/trace-format.md) from any C++17
// program, CUDA/HIP host code included. One header, the standard library only.
//
//   #include "ploc_trace.h"
//   ploc_trace::Writer w("run.trace", n);              // written to run.trace.tmp, renamed by finish()
//   w.meta_string("execution", "my-engine");
//   w.meta_raw("config", R"({"radius": 8, "ties": "paper", "leaves": "1"})");
//   w.meta_raw("choices", R"({"distance": "float64", "frame": "input", "morton": "own"})");
//   w.array("sort/order", order.data(), {n});          // any array of the table below, from host memory
//   for each iteration: w.iteration(count, clusters, nn, distance, new_node, next_position);  // nullptr: not recorded
//   w.array("nodes/lo", lo, {2 * n - 1, 3}); ...
//   w.finish();                                        // throws ploc_trace::Error on any failure
//
// The file is a stored (uncompressed) zip of .npy members and meta.json. Nothing is held twice in
// memory: an array goes from the caller's memory straight to the file (a chunked array through
// begin_array/append/end_array, e.g. copied from a GPU in pieces), and the per-iteration arrays,
// whose total length is known only at the end, are spooled to temporary files and copied into
// the archive by finish(). Archives up to 4 GiB (no zip64), about 40M primitives.
// `ploc verify TRACE [SCENE]` checks the result; `ploc debug TRACE` steps through it.
#ifndef PLOC_TRACE_H
#define PLOC_TRACE_H

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <initializer_list>
#include <stdexcept>
#include <string>
#include <vector>

namespace ploc_trace {

struct Error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The format's arrays: name, numpy dtype, shape in the trace's sizes (N primitives, M = 2N-1
// binary nodes, K+1 iteration offsets, S iteration entries, B final BVH nodes).
struct ArraySpec {
  const char* name;
  const char* dtype;
  const char* shape;
};

// BEGIN GENERATED ARRAYS (reference/io/writers/generate.py from reference/spec/schema/trace.py; do not edit)
inline constexpr ArraySpec kArrays[] = {
    {"frame/exponent", "<i4", "(1)"},
    {"morton/frame_lo", "<f4", "(3)"},
    {"morton/frame_hi", "<f4", "(3)"},
    {"morton/frame_scale", "<f4", "(3)"},
    {"morton/codes", "<u8", "(N)"},
    {"sort/order", "<i4", "(N)"},
    {"nodes/lo", "<f4", "(M, 3)"},
    {"nodes/hi", "<f4", "(M, 3)"},
    {"nodes/left", "<i4", "(M)"},
    {"nodes/right", "<i4", "(M)"},
    {"iterations/offsets", "<i8", "(K+1)"},
    {"iterations/clusters", "<i4", "(S)"},
    {"iterations/nn", "<i4", "(S)"},
    {"iterations/distance", "<f4", "(S)"},
    {"iterations/new_node", "<i4", "(S)"},
    {"iterations/next_position", "<i4", "(S)"},
    {"collapse/primitives", "<i4", "(M)"},
    {"collapse/area", "<f4", "(M)"},
    {"collapse/cost_leaf", "<f4", "(M)"},
    {"collapse/cost_interior", "<f4", "(M)"},
    {"collapse/cost", "<f4", "(M)"},
    {"collapse/collapsible", "|u1", "(M)"},
    {"collapse/state", "|u1", "(M)"},
    {"collapse/new_id", "<i4", "(M)"},
    {"bvh/lo", "<f4", "(B, 3)"},
    {"bvh/hi", "<f4", "(B, 3)"},
    {"bvh/left", "<i4", "(B)"},
    {"bvh/right", "<i4", "(B)"},
    {"bvh/first", "<i4", "(B)"},
    {"bvh/count", "<i4", "(B)"},
    {"bvh/prims", "<i4", "(N)"},
    {"scene/triangles", "<f4", "(N, 3, 3)"},
};
inline constexpr int kFormatVersion = 1;
// END GENERATED ARRAYS

inline const ArraySpec* find_array(const std::string& name) {
  for (const ArraySpec& a : kArrays)
    if (name == a.name) return &a;
  return nullptr;
}

template <class T> constexpr const char* dtype_of();
template <> constexpr const char* dtype_of<int32_t>() { return "<i4"; }
template <> constexpr const char* dtype_of<int64_t>() { return "<i8"; }
template <> constexpr const char* dtype_of<uint64_t>() { return "<u8"; }
template <> constexpr const char* dtype_of<float>() { return "<f4"; }
template <> constexpr const char* dtype_of<uint8_t>() { return "|u1"; }

namespace detail {

inline uint32_t crc32(uint32_t crc, const void* data, size_t size) {
  static uint32_t table[256];
  static bool ready = false;
  if (!ready) {
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      table[i] = c;
    }
    ready = true;
  }
  const unsigned char* p = static_cast<const unsigned char*>(data);
  crc = ~crc;
  for (size_t i = 0; i < size; ++i) crc = table[(crc ^ p[i]) & 0xFF] ^ (crc >> 8);
  return ~crc;
}

inline size_t itemsize(const char* dtype) { return static_cast<size_t>(dtype[2] - '0'); }

// A version 1.0 .npy header, padded so that magic + header is a multiple of 64 bytes.
inline std::string npy_header(const char* dtype, const std::vector<uint64_t>& shape) {
  std::string dims;
  for (uint64_t d : shape) dims += std::to_string(d) + ", ";
  if (shape.size() > 1) dims.resize(dims.size() - 2);  // (N,) for one dimension, (M, 3) for two
  std::string dict = std::string("{'descr': '") + dtype + "', 'fortran_order': False, 'shape': (" +
                     (shape.size() == 1 ? dims.substr(0, dims.size() - 1) : dims) + "), }";
  size_t total = 10 + dict.size() + 1;
  dict.append((64 - total % 64) % 64, ' ');
  dict += '\n';
  std::string out("\x93NUMPY\x01\x00", 8);
  out += static_cast<char>(dict.size() & 0xFF);
  out += static_cast<char>(dict.size() >> 8);
  return out + dict;
}

inline std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (unsigned char c : s) {
    if (c == '"' || c == '\\') out += '\\', out += static_cast<char>(c);
    else if (c < 0x20) { char buf[8]; std::snprintf(buf, sizeof buf, "\\u%04x", c); out += buf; }
    else out += static_cast<char>(c);
  }
  return out + "\"";
}

}  // namespace detail

class Writer {
 public:
  Writer(const std::string& path, uint64_t primitives) : path_(path), tmp_(path + ".tmp"), n_(primitives) {
    if (primitives < 1) throw Error("ploc_trace: a trace needs at least one primitive");
    out_ = std::fopen(tmp_.c_str(), "wb");
    if (!out_) throw Error("ploc_trace: cannot create " + tmp_);
    meta_string("format", "ploc-trace");
    meta_int("version", 1);
    meta_string("created_by", "ploc_trace.h");
    meta_string("execution", "foreign");
    meta_string("digest", "");
    meta_int("primitives", static_cast<int64_t>(primitives));
  }
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;
  ~Writer() {  // not finished: no half-written trace is left behind
    if (out_) { std::fclose(out_); std::remove(tmp_.c_str()); }
    for (Spool& s : spools_) if (s.file) std::fclose(s.file);
  }

  // meta.json entries; `raw` is inserted as JSON text (an object such as config or choices).
  void meta_string(const std::string& key, const std::string& value) { set_meta(key, detail::json_string(value)); }
  void meta_int(const std::string& key, int64_t value) { set_meta(key, std::to_string(value)); }
  void meta_raw(const std::string& key, const std::string& raw) { set_meta(key, raw); }

  // One whole array from memory (`count` = the product of `shape`).
  template <class T> void array(const std::string& name, const T* data, std::initializer_list<uint64_t> shape) {
    begin_array<T>(name, std::vector<uint64_t>(shape));
    append(data, left_);
    end_array();
  }
  template <class T> void begin_array(const std::string& name, const std::vector<uint64_t>& shape) {
    begin(name, dtype_of<T>(), shape);
  }
  template <class T> void append(const T* data, uint64_t count) {
    if (!open_) throw Error("ploc_trace: append outside begin_array/end_array");
    if (open_->dtype != dtype_of<T>()) throw Error(std::string("ploc_trace: ") + open_->name + " holds " + open_->dtype);
    if (count > left_) throw Error(std::string("ploc_trace: more data than the shape of ") + open_->name + " holds");
    write_data(data, count * sizeof(T));
    left_ -= count;
  }
  void end_array() {
    if (!open_) throw Error("ploc_trace: end_array without begin_array");
    if (left_ != 0) throw Error(std::string("ploc_trace: ") + open_->name + " is short by " + std::to_string(left_) + " elements");
    close_member();
  }

  // One PLOC iteration: `count` clusters; any pointer may be null (that array is not recorded),
  // the same ones in every iteration. Spooled to temporary files until finish().
  void iteration(uint64_t count, const int32_t* clusters, const int32_t* nn, const float* distance,
                 const int32_t* new_node, const int32_t* next_position) {
    const void* fields[5] = {clusters, nn, distance, new_node, next_position};
    if (spools_.empty()) {
      static const char* names[5] = {"iterations/clusters", "iterations/nn", "iterations/distance", "iterations/new_node",
                                     "iterations/next_position"};
      for (int f = 0; f < 5; ++f) {
        Spool s{names[f], f == 2 ? "<f4" : "<i4", nullptr};
        if (fields[f]) {
          s.file = std::tmpfile();
          if (!s.file) throw Error("ploc_trace: cannot create a temporary file for the iterations");
        }
        spools_.push_back(s);
      }
    }
    for (int f = 0; f < 5; ++f) {
      if ((fields[f] != nullptr) != (spools_[f].file != nullptr))
        throw Error(std::string("ploc_trace: ") + spools_[f].name + " is recorded in some iterations only");
      if (fields[f] && std::fwrite(fields[f], 4, count, spools_[f].file) != count) throw Error("ploc_trace: cannot spool the iterations (disk full?)");
    }
    offsets_.push_back(offsets_.back() + static_cast<int64_t>(count));
  }

  // Writes the iterations, iterations/offsets and meta.json, closes the zip and renames it into place.
  void finish() {
    if (open_) throw Error(std::string("ploc_trace: ") + open_->name + " was begun but not ended");
    uint64_t entries = static_cast<uint64_t>(offsets_.back());
    for (Spool& s : spools_) {
      if (!s.file) continue;
      std::rewind(s.file);
      begin(s.name, s.dtype, {entries});
      std::vector<char> buf(1 << 20);
      uint64_t bytes = entries * 4;
      while (bytes) {
        size_t got = std::fread(buf.data(), 1, bytes < buf.size() ? bytes : buf.size(), s.file);
        if (got == 0) throw Error("ploc_trace: cannot read back the spooled iterations");
        write_data(buf.data(), got);
        bytes -= got;
      }
      left_ = 0;
      close_member();
      std::fclose(s.file);
      s.file = nullptr;
    }
    array("iterations/offsets", offsets_.data(), {offsets_.size()});
    meta_int("iterations", static_cast<int64_t>(offsets_.size() - 1));
    std::string listing = "{";
    for (const Member& m : members_) {
      std::string dims;
      for (size_t i = 0; i < m.shape.size(); ++i) dims += (i ? ", " : "") + std::to_string(m.shape[i]);
      listing += (listing.size() > 1 ? ", " : "") + detail::json_string(m.name.substr(0, m.name.size() - 4)) + ": [\"" + m.dtype + "\", [" + dims + "]]";
    }
    set_meta("arrays", listing + "}");
    std::string meta = "{";
    for (size_t i = 0; i < meta_keys_.size(); ++i) meta += (i ? ",\n " : "\n ") + detail::json_string(meta_keys_[i]) + ": " + meta_values_[i];
    meta += "\n}\n";
    begin_member("meta.json", "", meta.size());
    write_data(meta.data(), meta.size());
    close_member();
    write_central_directory();
    if (std::fclose(out_) != 0) { out_ = nullptr; std::remove(tmp_.c_str()); throw Error("ploc_trace: cannot write " + tmp_); }
    out_ = nullptr;
    if (std::rename(tmp_.c_str(), path_.c_str()) != 0) { std::remove(tmp_.c_str()); throw Error("ploc_trace: cannot rename " + tmp_ + " to " + path_); }
  }

 private:
  struct Member {
    std::string name, dtype;
    std::vector<uint64_t> shape;
    uint64_t offset, size;
    uint32_t crc;
  };
  struct Spool {
    const char* name;
    const char* dtype;
    std::FILE* file;
  };

  void set_meta(const std::string& key, const std::string& value) {
    for (size_t i = 0; i < meta_keys_.size(); ++i)
      if (meta_keys_[i] == key) { meta_values_[i] = value; return; }
    meta_keys_.push_back(key);
    meta_values_.push_back(value);
  }

  void begin(const std::string& name, const char* dtype, const std::vector<uint64_t>& shape) {
    if (open_) throw Error(std::string("ploc_trace: ") + open_->name + " is still open");
    const ArraySpec* spec = find_array(name);
    if (!spec) throw Error("ploc_trace: " + name + " is not an array of the trace format");
    if (std::strcmp(spec->dtype, dtype) != 0) throw Error("ploc_trace: " + name + " is " + spec->dtype + ", not " + dtype);
    for (const Member& m : members_) if (m.name == name + ".npy") throw Error("ploc_trace: " + name + " is written twice");
    check_shape(*spec, shape);
    uint64_t count = 1;
    for (uint64_t d : shape) count *= d;
    std::string header = detail::npy_header(dtype, shape);
    begin_member(name + ".npy", dtype, header.size() + count * detail::itemsize(dtype));
    members_.back().shape = shape;
    write_data(header.data(), header.size());
    left_ = count;
  }

  // The table's shape, e.g. "(M, 3)": N is the primitive count, M = 2N - 1, a number is itself;
  // K+1, S and B (iterations, entries, BVH nodes) are the writer's to say.
  void check_shape(const ArraySpec& spec, const std::vector<uint64_t>& shape) const {
    std::vector<std::string> dims;
    std::string text(spec.shape), part;
    for (char c : text.substr(1, text.size() - 2)) {
      if (c == ',') { dims.push_back(part); part.clear(); } else if (c != ' ') part += c;
    }
    if (!part.empty()) dims.push_back(part);
    bool fits = dims.size() == shape.size();
    for (size_t i = 0; fits && i < dims.size(); ++i) {
      const std::string& d = dims[i];
      if (d == "N") fits = shape[i] == n_;
      else if (d == "M") fits = shape[i] == 2 * n_ - 1;
      else if (!d.empty() && d.find_first_not_of("0123456789") == std::string::npos) fits = shape[i] == std::stoull(d);
    }
    if (!fits) {
      std::string got;
      for (size_t i = 0; i < shape.size(); ++i) got += (i ? ", " : "") + std::to_string(shape[i]);
      throw Error(std::string("ploc_trace: ") + spec.name + " has shape (" + got + "), the format needs " + spec.shape +
                  " with N = " + std::to_string(n_));
    }
  }

  void begin_member(const std::string& name, const char* dtype, uint64_t size) {
    if (size >= 0xFFFFFFFFull) throw Error("ploc_trace: " + name + " exceeds 4 GiB (this writer writes no zip64)");
    long at = std::ftell(out_);
    members_.push_back(Member{name, dtype, {}, static_cast<uint64_t>(at), size, 0});
    open_ = &members_.back();
    local_header(*open_);
    crc_ = 0;
  }

  void write_data(const void* data, size_t bytes) {
    if (bytes && std::fwrite(data, 1, bytes, out_) != bytes) throw Error("ploc_trace: cannot write " + tmp_ + " (disk full?)");
    crc_ = detail::crc32(crc_, data, bytes);
  }

  void close_member() {
    Member& m = members_.back();
    m.crc = crc_;
    long end = std::ftell(out_);
    if (static_cast<uint64_t>(end) != m.offset + 30 + m.name.size() + m.size) throw Error("ploc_trace: internal size mismatch in " + m.name);
    std::fseek(out_, static_cast<long>(m.offset + 14), SEEK_SET);  // the CRC, known only now
    put32(m.crc);
    std::fseek(out_, end, SEEK_SET);
    open_ = nullptr;
  }

  void put16(uint32_t v) { unsigned char b[2] = {uint8_t(v), uint8_t(v >> 8)}; raw(b, 2); }
  void put32(uint32_t v) { unsigned char b[4] = {uint8_t(v), uint8_t(v >> 8), uint8_t(v >> 16), uint8_t(v >> 24)}; raw(b, 4); }
  void raw(const void* p, size_t n) { if (std::fwrite(p, 1, n, out_) != n) throw Error("ploc_trace: cannot write " + tmp_); }

  void local_header(const Member& m) {
    put32(0x04034b50); put16(20); put16(0); put16(0); put16(0); put16(0x21);  // stored, 1980-01-01
    put32(0); put32(static_cast<uint32_t>(m.size)); put32(static_cast<uint32_t>(m.size));
    put16(static_cast<uint32_t>(m.name.size())); put16(0); raw(m.name.data(), m.name.size());
  }

  void write_central_directory() {
    long start = std::ftell(out_);
    for (const Member& m : members_) {
      if (m.offset >= 0xFFFFFFFFull) throw Error("ploc_trace: the archive exceeds 4 GiB (this writer writes no zip64)");
      put32(0x02014b50); put16(20); put16(20); put16(0); put16(0); put16(0); put16(0x21);
      put32(m.crc); put32(static_cast<uint32_t>(m.size)); put32(static_cast<uint32_t>(m.size));
      put16(static_cast<uint32_t>(m.name.size())); put16(0); put16(0); put16(0); put16(0); put32(0);
      put32(static_cast<uint32_t>(m.offset)); raw(m.name.data(), m.name.size());
    }
    long end = std::ftell(out_);
    put32(0x06054b50); put16(0); put16(0); put16(static_cast<uint32_t>(members_.size())); put16(static_cast<uint32_t>(members_.size()));
    put32(static_cast<uint32_t>(end - start)); put32(static_cast<uint32_t>(start)); put16(0);
  }

  std::string path_, tmp_;
  uint64_t n_;
  std::FILE* out_ = nullptr;
  std::vector<Member> members_;
  Member* open_ = nullptr;
  uint64_t left_ = 0;
  uint32_t crc_ = 0;
  std::vector<Spool> spools_;
  std::vector<int64_t> offsets_{0};
  std::vector<std::string> meta_keys_, meta_values_;
};

}  // namespace ploc_trace

// ---- a C ABI over the writer, for C, Fortran or any FFI: 0 on success, else -1 and
// ploc_trace_error() says why. Define PLOC_TRACE_C_API in one translation unit to emit it; C code
// includes ploc_trace_c.h (the declarations) and links that unit.
#ifdef PLOC_TRACE_C_API
namespace ploc_trace::capi {
inline thread_local std::string last_error;
template <class F> int guard(F f) {
  try { f(); return 0; } catch (const std::exception& e) { last_error = e.what(); return -1; }
}
}  // namespace ploc_trace::capi
#define ploc_trace_guard ploc_trace::capi::guard
extern "C" {
typedef struct ploc_trace_writer ploc_trace_writer;
const char* ploc_trace_error(void) { return ploc_trace::capi::last_error.c_str(); }
ploc_trace_writer* ploc_trace_open(const char* path, uint64_t primitives) {
  ploc_trace::Writer* w = nullptr;
  if (ploc_trace_guard([&] { w = new ploc_trace::Writer(path, primitives); }) != 0) return nullptr;
  return reinterpret_cast<ploc_trace_writer*>(w);
}
#define PLOC_TRACE_W reinterpret_cast<ploc_trace::Writer*>(w)
int ploc_trace_meta_raw(ploc_trace_writer* w, const char* key, const char* json) { return ploc_trace_guard([&] { PLOC_TRACE_W->meta_raw(key, json); }); }
int ploc_trace_meta_string(ploc_trace_writer* w, const char* key, const char* value) { return ploc_trace_guard([&] { PLOC_TRACE_W->meta_string(key, value); }); }
int ploc_trace_array_i32(ploc_trace_writer* w, const char* name, const int32_t* d, uint64_t rows, uint64_t cols) {
  return ploc_trace_guard([&] { cols ? PLOC_TRACE_W->array(name, d, {rows, cols}) : PLOC_TRACE_W->array(name, d, {rows}); });
}
int ploc_trace_array_f32(ploc_trace_writer* w, const char* name, const float* d, uint64_t rows, uint64_t cols) {
  return ploc_trace_guard([&] { cols ? PLOC_TRACE_W->array(name, d, {rows, cols}) : PLOC_TRACE_W->array(name, d, {rows}); });
}
int ploc_trace_array_u64(ploc_trace_writer* w, const char* name, const uint64_t* d, uint64_t rows) {
  return ploc_trace_guard([&] { PLOC_TRACE_W->array(name, d, {rows}); });
}
int ploc_trace_iteration(ploc_trace_writer* w, uint64_t count, const int32_t* clusters, const int32_t* nn, const float* distance,
                         const int32_t* new_node, const int32_t* next_position) {
  return ploc_trace_guard([&] { PLOC_TRACE_W->iteration(count, clusters, nn, distance, new_node, next_position); });
}
int ploc_trace_finish(ploc_trace_writer* w) {  // finishes and frees the writer, whatever the result
  int rc = ploc_trace_guard([&] { PLOC_TRACE_W->finish(); });
  delete PLOC_TRACE_W;
  return rc;
}
void ploc_trace_abandon(ploc_trace_writer* w) { delete PLOC_TRACE_W; }  // no file is left
#undef PLOC_TRACE_W
}
#undef ploc_trace_guard
#endif  // PLOC_TRACE_C_API

#endif  // PLOC_TRACE_H
