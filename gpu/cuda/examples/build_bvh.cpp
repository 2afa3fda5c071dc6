// The C++ API without Python: build the BVH of a .npy scene (float32 (N, 3, 3) triangles or
// (N, 2, 3) boxes) and print its size and an FNV-1a hash of the canonical arrays, which
// tests/test_native.py compares with the reference's tree.
//
//     ploc_example scene.npy [radius] [leaves: 1 | adaptive | k] [ties: robust | paper]
//     ploc_example --digests [--radii=1,14,300,800] scene.npy ...
//     ploc_example --limits
//
// Without arguments it builds a small grid of boxes and checks the tree's basic invariants
// (the ctest). --digests prints one line per scene, radius, tie rule and leaves (1, adaptive):
// "scene r ties leaves nodes fnv1a", the same lines from either backend for the same trees
// (gpu/cuda/device_check.sh compares the CUDA program's with the native one's). --limits checks
// that the primitive-count guard (config.h: kMaxPrimitives) refuses one primitive too many
// before reading or allocating anything.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "ploc/api.h"

namespace {

// A minimal .npy reader for little-endian float32 C-order arrays of shape (N, 3, 3) or (N, 2, 3).
std::vector<float> read_npy_boxes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error(path + ": cannot open");
  char magic[8];
  f.read(magic, 8);
  if (std::memcmp(magic, "\x93NUMPY", 6) != 0) throw std::runtime_error(path + ": not a .npy file");
  uint32_t header_len = 0;
  if (magic[6] == 1) {
    uint16_t h;
    f.read(reinterpret_cast<char*>(&h), 2);
    header_len = h;
  } else {
    f.read(reinterpret_cast<char*>(&header_len), 4);
  }
  std::string header(header_len, ' ');
  f.read(&header[0], header_len);
  if (header.find("'<f4'") == std::string::npos) throw std::runtime_error(path + ": expected dtype <f4");
  if (header.find("'fortran_order': False") == std::string::npos) throw std::runtime_error(path + ": expected C order");
  const size_t open = header.find('('), comma = header.find(',', open);
  const size_t n = std::stoull(header.substr(open + 1, comma - open - 1));
  const bool triangles = header.find(", 3, 3)") != std::string::npos;
  const size_t corners = triangles ? 3 : 2;
  std::vector<float> raw(n * corners * 3);
  f.read(reinterpret_cast<char*>(raw.data()), static_cast<std::streamsize>(raw.size() * sizeof(float)));
  if (!f) throw std::runtime_error(path + ": truncated");
  std::vector<float> boxes(n * 6);
  for (size_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) {
      float lo = raw[i * corners * 3 + a], hi = lo;
      for (size_t c = 1; c < corners; ++c) {
        const float v = raw[(i * corners + c) * 3 + a];
        lo = v < lo ? v : lo;
        hi = v > hi ? v : hi;
      }
      boxes[6 * i + a] = lo + 0.0f;  // no -0.0, as ploc.reference.tools.scenes.check_primitives
      boxes[6 * i + 3 + a] = hi + 0.0f;
    }
  return boxes;
}

uint64_t fnv1a(uint64_t h, const void* data, size_t bytes) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < bytes; ++i) h = (h ^ p[i]) * 1099511628211ull;
  return h;
}

// FNV-1a over the canonical arrays, in tests/test_native.py's order.
uint64_t digest(const ploc::Bvh& bvh, size_t n) {
  const size_t m = bvh.node_count();
  uint64_t h = 1469598103934665603ull;
  h = fnv1a(h, bvh.lo.data(), 3 * m * sizeof(float));
  h = fnv1a(h, bvh.hi.data(), 3 * m * sizeof(float));
  h = fnv1a(h, bvh.left.data(), m * sizeof(int32_t));
  h = fnv1a(h, bvh.right.data(), m * sizeof(int32_t));
  h = fnv1a(h, bvh.first.data(), m * sizeof(int32_t));
  h = fnv1a(h, bvh.count.data(), m * sizeof(int32_t));
  h = fnv1a(h, bvh.prims.data(), n * sizeof(int32_t));
  return h;
}

std::string base_name(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  const std::string file = slash == std::string::npos ? path : path.substr(slash + 1);
  return file.substr(0, file.rfind('.'));
}

int digests(int argc, char** argv) {
  std::vector<int> radii{1, 14, 300, 800};
  int first = 2;
  if (argc > 2 && std::strncmp(argv[2], "--radii=", 8) == 0) {
    radii.clear();
    for (const char* p = argv[2] + 8; *p;) {
      char* end = nullptr;
      radii.push_back(static_cast<int>(std::strtol(p, &end, 10)));
      p = *end == ',' ? end + 1 : end;
    }
    first = 3;
  }
  for (int a = first; a < argc; ++a) {
    const std::vector<float> boxes = read_npy_boxes(argv[a]);
    const size_t n = boxes.size() / 6;
    for (int r : radii)
      for (ploc::Ties ties : {ploc::Ties::robust, ploc::Ties::paper})
        for (int32_t leaves : {1, ploc::Config::kAdaptive}) {
          ploc::Config config;
          config.radius = r;
          config.ties = ties;
          config.leaves = leaves;
          const ploc::Bvh bvh = ploc::build(boxes.data(), n, config);
          std::printf("%s %d %s %s %zu %016llx\n", base_name(argv[a]).c_str(), r, ploc::to_string(ties),
                      ploc::leaves_to_string(leaves).c_str(), bvh.node_count(),
                      static_cast<unsigned long long>(digest(bvh, n)));
          std::fflush(stdout);  // a fault in the next build keeps this line
        }
  }
  return 0;
}

// The guard must refuse before touching the boxes: one box of storage stands for kMaxPrimitives + 1.
int limits() {
  const float one_box[6] = {0, 0, 0, 1, 1, 1};
  for (size_t n : {size_t(0), ploc::kMaxPrimitives + 1, size_t(1) << 31}) {
    try {
      ploc::build(one_box, n, ploc::Config{});
      std::fprintf(stderr, "%zu primitives were accepted\n", n);
      return 1;
    } catch (const std::invalid_argument& e) {
      std::printf("%zu refused: %s\n", n, e.what());
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    if (argc > 1 && std::string(argv[1]) == "--digests") return digests(argc, argv);
    if (argc > 1 && std::string(argv[1]) == "--limits") return limits();
    std::vector<float> boxes;
    ploc::Config config;
    if (argc > 1) {
      boxes = read_npy_boxes(argv[1]);
      if (argc > 2) config.radius = std::stoi(argv[2]);
      if (argc > 3) config.leaves = ploc::parse_leaves(argv[3]);
      if (argc > 4) config.ties = ploc::parse<ploc::Ties>(argv[4]);
    } else {
      for (int i = 0; i < 1000; ++i) {  // a 10 x 10 x 10 grid of unit boxes
        const float x = float(i % 10), y = float(i / 10 % 10), z = float(i / 100);
        boxes.insert(boxes.end(), {x, y, z, x + 0.5f, y + 0.5f, z + 0.5f});
      }
      config.leaves = ploc::Config::kAdaptive;
    }
    const size_t n = boxes.size() / 6;
    const ploc::Bvh bvh = ploc::build(boxes.data(), n, config);
    const size_t m = bvh.node_count();
    size_t leaves = 0, listed = 0;
    for (size_t v = 0; v < m; ++v)
      if (bvh.left[v] < 0) {
        ++leaves;
        listed += static_cast<size_t>(bvh.count[v]);
      } else if (bvh.left[v] <= static_cast<int32_t>(v) || bvh.right[v] <= static_cast<int32_t>(v)) {
        std::fprintf(stderr, "node %zu: a child does not come after its parent\n", v);
        return 1;
      }
    if (listed != n) {
      std::fprintf(stderr, "leaves list %zu primitives, expected %zu\n", listed, n);
      return 1;
    }
    const uint64_t h = digest(bvh, n);
    std::printf("backend %s\nprimitives %zu\nnodes %zu\nleaves %zu\nfnv1a %016llx\n", ploc::backend_name(), n, m,
                leaves, static_cast<unsigned long long>(h));
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
}
