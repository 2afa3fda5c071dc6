// A plain PLOC on the CPU, written as someone outside PLOC Lab would (Meister and Bittner 2018,
// Algorithm 1): its own Morton codes (10 bits per axis, z first, from double centroids in the
// input's coordinates), std::sort, float64 surface-area distances in input coordinates, the
// paper's tie rule (the lowest slot among equal distances), a fixed radius, one primitive per
// leaf. It records its run with ploc_trace.h and shares no code with PLOC Lab.
//
//   ploc_plain BOXES.npy OUT.trace [RADIUS]      BOXES: float32 (N, 2, 3), lo then hi
//
// Built with -DBUG_NONMUTUAL it also merges the last two slots when the second-last's neighbour
// is the last but not the other way round (and neither is in a mutual pair): a rare case. Built
// with -DBUG_WINDOW its window stops one slot short at the end of the array. Either prints
// "bug: iteration K slot I" on stderr where the bug first changes the run. With $PLOC_PLAIN_TIMING
// set it prints the seconds spent in the trace writer's calls (the cost of recording).
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>
#include <vector>

#include "ploc_trace.h"

using Box = std::array<float, 6>;  // lo x y z, hi x y z

static std::vector<Box> read_boxes(const char* path) {
  std::FILE* f = std::fopen(path, "rb");
  if (!f) throw std::runtime_error(std::string("cannot open ") + path);
  char magic[10];
  if (std::fread(magic, 1, 10, f) != 10 || std::memcmp(magic, "\x93NUMPY", 6) != 0) throw std::runtime_error("not a .npy file");
  size_t len = static_cast<unsigned char>(magic[8]) | (static_cast<unsigned char>(magic[9]) << 8);
  std::string header(len, ' ');
  if (std::fread(&header[0], 1, len, f) != len) throw std::runtime_error("short .npy header");
  if (header.find("'<f4'") == std::string::npos || header.find("False") == std::string::npos)
    throw std::runtime_error("expected float32 C-order boxes");
  size_t at = header.find("'shape': (");
  size_t n = std::stoul(header.substr(at + 10));
  std::vector<Box> boxes(n);
  if (std::fread(boxes.data(), sizeof(Box), n, f) != n) throw std::runtime_error("short .npy data");
  std::fclose(f);
  return boxes;
}

static double area(const Box& b) {
  double dx = double(b[3]) - b[0], dy = double(b[4]) - b[1], dz = double(b[5]) - b[2];
  return 2.0 * (dx * dy + dy * dz + dz * dx);
}

static Box merged(const Box& a, const Box& b) {
  Box u;
  for (int i = 0; i < 3; ++i) u[i] = std::min(a[i], b[i]), u[i + 3] = std::max(a[i + 3], b[i + 3]);
  return u;
}

static uint32_t spread(uint32_t v) {  // 10 bits -> every third bit
  v &= 0x3FF;
  v = (v | (v << 16)) & 0x030000FF;
  v = (v | (v << 8)) & 0x0300F00F;
  v = (v | (v << 4)) & 0x030C30C3;
  v = (v | (v << 2)) & 0x09249249;
  return v;
}

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: ploc_plain BOXES.npy OUT.trace [RADIUS]\n");
    return 2;
  }
  try {
    const std::vector<Box> boxes = read_boxes(argv[1]);
    const int radius = argc > 3 ? std::atoi(argv[3]) : 8;
    const int n = static_cast<int>(boxes.size());
    double writing = 0.0;  // seconds inside the writer's calls
    auto timed = [&writing](auto call) {
      auto start = std::chrono::steady_clock::now();
      call();
      writing += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    };
    ploc_trace::Writer w(argv[2], n);
    w.meta_string("execution", "ploc_plain.cpp");
    w.meta_raw("config", "{\"radius\": " + std::to_string(radius) + ", \"ties\": \"paper\", \"leaves\": \"1\"}");
    w.meta_raw("choices", "{\"distance\": \"float64\", \"frame\": \"input\", \"ties\": \"paper\", \"morton\": \"own\", \"radius\": " +
                              std::to_string(radius) + ", \"radius_schedule\": \"fixed\", \"leaves\": \"1\"}");

    // Morton codes of the centroids, in the centroids' bounding box.
    std::vector<double> c(3 * size_t(n));
    double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
    for (int i = 0; i < n; ++i)
      for (int a = 0; a < 3; ++a) {
        c[3 * i + a] = 0.5 * (double(boxes[i][a]) + boxes[i][a + 3]);
        lo[a] = std::min(lo[a], c[3 * i + a]);
        hi[a] = std::max(hi[a], c[3 * i + a]);
      }
    std::vector<uint64_t> codes(n);
    for (int i = 0; i < n; ++i) {
      uint32_t q[3];
      for (int a = 0; a < 3; ++a) {
        double extent = hi[a] - lo[a];
        double t = extent > 0 ? (c[3 * i + a] - lo[a]) / extent : 0.0;
        q[a] = static_cast<uint32_t>(std::min(1023.0, std::floor(t * 1024.0)));
      }
      codes[i] = (spread(q[2]) << 2) | (spread(q[1]) << 1) | spread(q[0]);
    }
    std::vector<int32_t> order(n);
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](int32_t a, int32_t b) { return codes[a] != codes[b] ? codes[a] < codes[b] : a < b; });
    timed([&] { w.array("morton/codes", codes.data(), {uint64_t(n)}); });
    timed([&] { w.array("sort/order", order.data(), {uint64_t(n)}); });

    // The binary tree: leaf of the i-th sorted primitive at n-1+i, merges numbered down from n-2.
    const int m = 2 * n - 1;
    std::vector<Box> node(m);
    std::vector<int32_t> left(m, -1), right(m, -1);
    for (int i = 0; i < n; ++i) node[n - 1 + i] = boxes[order[i]];
    std::vector<int32_t> clusters(n);
    for (int i = 0; i < n; ++i) clusters[i] = n - 1 + i;
    int next_id = n - 1;
    [[maybe_unused]] bool bug_reported = false;
    for (int k = 0; clusters.size() > 1; ++k) {
      const int count = static_cast<int>(clusters.size());
      std::vector<int32_t> nn(count), new_node(count, -1), next_position(count, -1);
      std::vector<float> distance(count);
      for (int i = 0; i < count; ++i) {
        int best = -1;
        double best_d = std::numeric_limits<double>::infinity();
        int first = std::max(0, i - radius), last = std::min(count - 1, i + radius);
#ifdef BUG_WINDOW
        int right_most = last;
        if (last == count - 1) last = count - 2;  // off by one at the array's end
#endif
        for (int j = first; j <= last; ++j) {
          if (j == i) continue;
          double d = area(merged(node[clusters[i]], node[clusters[j]]));
          if (d < best_d) best_d = d, best = j;  // ascending j, strict <: the lowest slot wins ties
        }
#ifdef BUG_WINDOW
        if (best < 0) best = i == 0 ? 1 : i - 1, best_d = area(merged(node[clusters[i]], node[clusters[best]]));
        if (!bug_reported && right_most == count - 1 && count - 1 != i) {
          double d = area(merged(node[clusters[i]], node[clusters[count - 1]]));
          if (d < best_d) {
            std::fprintf(stderr, "bug: iteration %d slot %d\n", k, i);
            bug_reported = true;
          }
        }
#endif
        nn[i] = best;
        distance[i] = static_cast<float>(best_d);
      }
      std::vector<char> merges(count, 0), emptied(count, 0);
      for (int i = 0; i < count; ++i)
        if (nn[nn[i]] == i && i < nn[i]) merges[i] = 1, emptied[nn[i]] = 1;
#ifdef BUG_NONMUTUAL
      {
        int a = count - 2, b = count - 1;
        bool paired_a = nn[nn[a]] == a, paired_b = nn[nn[b]] == b;
        if (count >= 3 && nn[a] == b && nn[b] != a && !paired_a && !paired_b) {
          merges[a] = 1, emptied[b] = 1;
          if (!bug_reported) std::fprintf(stderr, "bug: iteration %d slot %d\n", k, a), bug_reported = true;
        }
      }
#endif
      int made = 0;
      for (int i = 0; i < count; ++i) made += merges[i];
      int id = next_id - made;
      std::vector<int32_t> following;
      for (int i = 0; i < count; ++i) {
        if (emptied[i]) continue;
        if (merges[i]) {
          int j = nn[i];
          new_node[i] = id;
          left[id] = clusters[i], right[id] = clusters[j];
          node[id] = merged(node[clusters[i]], node[clusters[j]]);
          next_position[i] = static_cast<int32_t>(following.size());
          following.push_back(id++);
        } else {
          next_position[i] = static_cast<int32_t>(following.size());
          following.push_back(clusters[i]);
        }
      }
      next_id -= made;
      timed([&] { w.iteration(count, clusters.data(), nn.data(), distance.data(), new_node.data(), next_position.data()); });
      clusters.swap(following);
      if (made == 0) throw std::runtime_error("no mutual pair: the loop would not end");
    }
    std::vector<float> lo_f(3 * size_t(m)), hi_f(3 * size_t(m));
    for (int v = 0; v < m; ++v)
      for (int a = 0; a < 3; ++a) lo_f[3 * v + a] = node[v][a], hi_f[3 * v + a] = node[v][a + 3];
    timed([&] { w.array("nodes/lo", lo_f.data(), {uint64_t(m), 3}); });
    timed([&] { w.array("nodes/hi", hi_f.data(), {uint64_t(m), 3}); });
    timed([&] { w.array("nodes/left", left.data(), {uint64_t(m)}); });
    timed([&] { w.array("nodes/right", right.data(), {uint64_t(m)}); });
    // The final BVH: the binary tree itself, one primitive per leaf.
    std::vector<int32_t> first(m), count(m);
    for (int v = 0; v < m; ++v) first[v] = left[v] < 0 ? v - (n - 1) : -1, count[v] = left[v] < 0 ? 1 : 0;
    timed([&] { w.array("bvh/lo", lo_f.data(), {uint64_t(m), 3}); });
    timed([&] { w.array("bvh/hi", hi_f.data(), {uint64_t(m), 3}); });
    timed([&] { w.array("bvh/left", left.data(), {uint64_t(m)}); });
    timed([&] { w.array("bvh/right", right.data(), {uint64_t(m)}); });
    timed([&] { w.array("bvh/first", first.data(), {uint64_t(m)}); });
    timed([&] { w.array("bvh/count", count.data(), {uint64_t(m)}); });
    timed([&] { w.array("bvh/prims", order.data(), {uint64_t(n)}); });
    timed([&] { w.finish(); });
    if (std::getenv("PLOC_PLAIN_TIMING")) std::fprintf(stderr, "trace writing: %.3f s\n", writing);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ploc_plain: %s\n", e.what());
    return 1;
  }
  return 0;
}
