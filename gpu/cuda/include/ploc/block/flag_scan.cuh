// Block scope (CUDA only): the exclusive scan of the packed merge flags (merging << 32 | kept,
// device/merge.h) over one tile of B slots, one slot per thread, from warp ballots: each warp
// counts its flags (warp/flag_scan.cuh), the warp totals go through shared memory, and each
// thread adds the totals of the warps before its own. B is a multiple of 32, at most 1024.
#pragma once

#include <cstdint>

#include "../warp/flag_scan.cuh"

PLOC_DETAIL_BEGIN

template <int B>
struct BlockFlagScan {
  static_assert(B % 32 == 0 && B <= 1024, "B must be a multiple of 32, at most 1024");
  static constexpr int kWarps = B / 32;
  struct TempStorage {
    uint32_t merging[kWarps];
    uint32_t kept[kWarps];
  };

  // The tile-exclusive prefix of `flags` at this thread, and the tile's total. Every thread of
  // the block must call it; the caller syncs before reusing `tmp`.
  __device__ __forceinline__ static uint64_t exclusive(uint64_t flags, TempStorage& tmp, uint64_t& total) {
    const int w = static_cast<int>(threadIdx.x >> 5), lane = static_cast<int>(threadIdx.x & 31u);
    uint32_t merging_below, merging_warp, kept_below, kept_warp;
    warp::flag_scan((flags >> 32) != 0, merging_below, merging_warp);
    warp::flag_scan((flags & 0xFFFFFFFFull) != 0, kept_below, kept_warp);
    if (lane == 0) {
      tmp.merging[w] = merging_warp;
      tmp.kept[w] = kept_warp;
    }
    __syncthreads();
    uint32_t merging_before = 0, kept_before = 0, merging_all = 0, kept_all = 0;
#pragma unroll
    for (int k = 0; k < kWarps; ++k) {
      const uint32_t m = tmp.merging[k], p = tmp.kept[k];
      merging_before += k < w ? m : 0u;
      kept_before += k < w ? p : 0u;
      merging_all += m;
      kept_all += p;
    }
    total = (static_cast<uint64_t>(merging_all) << 32) | kept_all;
    return (static_cast<uint64_t>(merging_before + merging_below) << 32) | (kept_before + kept_below);
  }
};

PLOC_DETAIL_END
