// Block scope (CUDA only): the window schedule of the nearest-neighbour search with the window
// in shared memory (PLOC++, Benthin et al. 2022). A block takes a tile of B clusters [s, e),
// loads the B + 2r boxes [s - r, e + r) once, and each thread takes window slots p < e: it
// evaluates d(p, p + o) for o = 1 .. r once, keeps p's own best key in a register and offers
// the other end its key with a shared-memory atomicMin; at the end p's register joins its
// shared key. The keys are those of block/window.h, so the result is the reference's.
//
//   shared memory:  keys [B + 2r] uint64 | lx ly lz hx hy hz [B + 2r] float each (scaled)
//
// Blocks loop over tiles (grid-stride), so any grid size is correct; the cluster count is read
// from device memory, so the host need not know it (device/iterate_cuda.cuh).
#pragma once

#include <cstdint>

#include "window.h"

PLOC_DETAIL_BEGIN

struct LoopState;

// In size_t: the radius may be anything up to N - 2 < 2^30, and B + 2r would overflow an int.
inline size_t window_shared_bytes(int block, int radius) {
  return (static_cast<size_t>(block) + 2 * static_cast<size_t>(radius)) * (sizeof(uint64_t) + 6 * sizeof(float));
}

template <int B>
__global__ void __launch_bounds__(B)
    window_search_kernel(const Cluster* clusters, float s, const int32_t* count_ptr, int32_t radius, Ties ties, int32_t* nn,
                         float* distance) {
  const int32_t c = *count_ptr;
  if (c <= 1) return;
  const int32_t r = radius < c - 1 ? radius : c - 1;
  const int32_t capacity = B + 2 * radius;  // fits: the launch allocates for the largest radius
  extern __shared__ uint64_t shared[];
  uint64_t* key = shared;
  float* box = reinterpret_cast<float*>(shared + capacity);
  const int32_t tiles = (c + B - 1) / B;
  for (int32_t t = blockIdx.x; t < tiles; t += gridDim.x) {
    const Tile w = tile_of(t, B, c, r);
    for (int32_t k = threadIdx.x; k < w.w1 - w.w0; k += B) {
      const float4* c = reinterpret_cast<const float4*>(clusters + w.w0 + k);  // two 16-byte loads
      const float4 lo = c[0], hi = c[1];
      key[k] = kNoCandidate;
      box[k] = lo.x * s;  // into the normalised frame (block/window.h)
      box[capacity + k] = lo.y * s;
      box[2 * capacity + k] = lo.z * s;
      box[3 * capacity + k] = hi.x * s;
      box[4 * capacity + k] = hi.y * s;
      box[5 * capacity + k] = hi.z * s;
    }
    __syncthreads();
    for (int32_t p = w.w0 + static_cast<int32_t>(threadIdx.x); p < w.e; p += B) {
      const int32_t k = p - w.w0;
      const float lx = box[k], ly = box[capacity + k], lz = box[2 * capacity + k];
      const float hx = box[3 * capacity + k], hy = box[4 * capacity + k], hz = box[5 * capacity + k];
      uint64_t best = kNoCandidate;
      const int32_t o_first = w.s - p > 1 ? w.s - p : 1;  // a halo slot only pairs into the tile
      for (int32_t o = o_first; o <= r && p + o < w.w1; ++o) {
        const int32_t q = k + o;
        const float d = union_area(lx, ly, lz, hx, hy, hz, box[q], box[capacity + q], box[2 * capacity + q],
                                   box[3 * capacity + q], box[4 * capacity + q], box[5 * capacity + q]);
        const uint64_t mine = pack_key(d, forward_code(p, o, ties));
        best = mine < best ? mine : best;
        atomicMin(reinterpret_cast<unsigned long long*>(key + q),
                  static_cast<unsigned long long>(pack_key(d, backward_code(p + o, o, ties))));
      }
      if (p >= w.s) atomicMin(reinterpret_cast<unsigned long long*>(key + k), static_cast<unsigned long long>(best));
    }
    __syncthreads();
    for (int32_t i = w.s + static_cast<int32_t>(threadIdx.x); i < w.e; i += B) {
      const uint64_t best = key[i - w.w0];
      nn[i] = neighbour_of(i, best, ties);
      if (distance) distance[i] = key_distance(best);
    }
    __syncthreads();  // the next tile reuses the window
  }
}

// The direct schedule (block/window.h) for radii whose window does not fit in shared memory.
__global__ void direct_search_kernel(const Cluster* clusters, float s, const int32_t* count_ptr, int32_t radius, Ties ties,
                                     int32_t* nn, float* distance) {
  const int32_t c = *count_ptr;
  if (c <= 1) return;
  const int32_t r = radius < c - 1 ? radius : c - 1;
  for (int32_t i = blockIdx.x * blockDim.x + threadIdx.x; i < c; i += gridDim.x * blockDim.x) {
    const uint64_t best = nearest_key_direct(clusters, i, c, r, ties, s);
    nn[i] = neighbour_of(i, best, ties);
    if (distance) distance[i] = key_distance(best);
  }
}

PLOC_DETAIL_END
