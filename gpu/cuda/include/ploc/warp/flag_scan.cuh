// Warp scope (CUDA only): an exclusive count of set flags across the lanes of a warp with one
// ballot and two popcounts, the building block of the block-level flag scan (stream compaction's
// classic warp trick). Every lane of the warp must call it (full mask).
#pragma once

#include <cstdint>

#include "../system.h"

PLOC_DETAIL_BEGIN
namespace warp {

// below: set flags among lanes 0 .. lane-1; total: set flags in the warp.
__device__ __forceinline__ void flag_scan(bool flag, uint32_t& below, uint32_t& total) {
  const uint32_t lane = threadIdx.x & 31u;
  const uint32_t ballot = __ballot_sync(0xFFFFFFFFu, flag);
  below = static_cast<uint32_t>(__popc(ballot & ((1u << lane) - 1u)));
  total = static_cast<uint32_t>(__popc(ballot));
}

}  // namespace warp
PLOC_DETAIL_END
