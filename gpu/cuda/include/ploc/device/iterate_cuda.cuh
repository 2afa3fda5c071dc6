// The PLOC iterations on the GPU with the cluster count kept on the device (CUDA only).
//
// One iteration is four launches on the build's stream, none of which needs the host; the first
// is the step nearest_neighbours, the other three the fused pass mutual_merges+compaction:
//   search   nearest neighbours (block/window_search.cuh, or the direct kernel for wide radii)
//   count    each tile of B slots counts its packed merge flags (block/flag_scan.cuh)
//   scan     one block scans the tile counts into tile offsets, and writes the next count and
//            next free id into the loop state (double-buffered by iteration parity, so readers
//            of this iteration's values never race with the writer of the next ones)
//   merge    each tile rescans its flags from its offset and writes merges and compaction
//            (device/merge.h's per-slot function, the one the native backend runs)
// Every kernel reads the count from the loop state and loops over tiles (grid-stride), so a
// launch sized for an old, larger count is correct and one past the last iteration exits at once.
// The host enqueues several iterations before it reads the count back; how many it predicts from
// the observed shrink rate (an overshoot costs a few empty launches, an undershoot one more read).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <cub/block/block_scan.cuh>
#include <thrust/for_each.h>
#include <thrust/iterator/counting_iterator.h>

#include "../api.h"
#include "../block/flag_scan.cuh"
#include "../block/window_search.cuh"
#include "clustering.h"
#include "context.h"
#include "merge.h"

PLOC_DETAIL_BEGIN

struct LoopState {
  int32_t count[2];      // clusters at the start of an iteration of each parity
  int32_t next_free[2];  // interior ids 0 .. next_free-1 still unassigned
  int32_t iterations;    // iterations done (with more than one cluster)
  int32_t error;         // 1: an iteration found no mutual pair (cannot happen; checked anyway)
};

constexpr int kMergeBlock = 256;
constexpr int kSearchBlock = 256;
constexpr int kScanBlock = 1024;
constexpr size_t kSharedLimit = 48 * 1024;  // no opt-in needed below this

template <int B>
__global__ void __launch_bounds__(B) mutual_merges_count_kernel(const LoopState* st, int parity, const int32_t* nn,
                                                        uint64_t* tile_sums) {
  const int32_t c = st->count[parity];
  if (c <= 1) return;
  __shared__ typename BlockFlagScan<B>::TempStorage tmp;
  const int32_t tiles = (c + B - 1) / B;
  for (int32_t t = blockIdx.x; t < tiles; t += gridDim.x) {
    const int32_t i = t * B + static_cast<int32_t>(threadIdx.x);
    const uint64_t flags = i < c ? merge_flags(i, nn) : 0;
    uint64_t total;
    BlockFlagScan<B>::exclusive(flags, tmp, total);
    if (threadIdx.x == 0) tile_sums[t] = total;
    __syncthreads();
  }
}

template <int B>
__global__ void __launch_bounds__(kScanBlock) mutual_merges_scan_kernel(LoopState* st, int parity, uint64_t* tile_sums,
                                                                int32_t* batch_begin) {
  const int32_t c = st->count[parity], next_free = st->next_free[parity];
  if (c <= 1) {
    if (threadIdx.x == 0) {
      st->count[parity ^ 1] = c;
      st->next_free[parity ^ 1] = next_free;
    }
    return;
  }
  using Scan = cub::BlockScan<uint64_t, kScanBlock>;
  __shared__ typename Scan::TempStorage tmp;
  __shared__ uint64_t carry;
  if (threadIdx.x == 0) carry = 0;
  __syncthreads();
  const int32_t tiles = (c + B - 1) / B;
  for (int32_t base = 0; base < tiles; base += kScanBlock) {
    const int32_t t = base + static_cast<int32_t>(threadIdx.x);
    const uint64_t value = t < tiles ? tile_sums[t] : 0;
    uint64_t prefix, aggregate;
    Scan(tmp).ExclusiveSum(value, prefix, aggregate);
    const uint64_t offset = carry;
    if (t < tiles) tile_sums[t] = offset + prefix;
    __syncthreads();
    if (threadIdx.x == 0) carry = offset + aggregate;
    __syncthreads();
  }
  if (threadIdx.x == 0) {
    const int32_t merges = static_cast<int32_t>(carry >> 32), kept = static_cast<int32_t>(carry & kKeptMask);
    if (merges < 1) {  // stop the loop; the host reports it
      st->error = 1;
      st->count[parity ^ 1] = 1;
      st->next_free[parity ^ 1] = next_free;
      return;
    }
    st->count[parity ^ 1] = kept;
    st->next_free[parity ^ 1] = next_free - merges;
    batch_begin[st->iterations] = next_free - merges;
    st->iterations += 1;
  }
}

template <int B>
__global__ void __launch_bounds__(B)
    mutual_merges_compaction_kernel(const LoopState* st, int parity, const int32_t* nn, const uint64_t* tile_offsets, const Cluster* cur,
                 Cluster* next, NodeArrays nodes, int32_t* new_node, int32_t* next_position) {
  const int32_t c = st->count[parity];
  if (c <= 1 || st->error) return;
  const int32_t next_free = st->next_free[parity];
  const int32_t merges = next_free - st->next_free[parity ^ 1];
  __shared__ typename BlockFlagScan<B>::TempStorage tmp;
  const int32_t tiles = (c + B - 1) / B;
  for (int32_t t = blockIdx.x; t < tiles; t += gridDim.x) {
    const int32_t i = t * B + static_cast<int32_t>(threadIdx.x);
    const uint64_t flags = i < c ? merge_flags(i, nn) : 0;
    uint64_t total;
    const uint64_t prefix = tile_offsets[t] + BlockFlagScan<B>::exclusive(flags, tmp, total);
    if (i < c)
      mutual_merge_and_compaction(i, prefix, flags, merges, next_free, nn, cur, next, nodes, new_node, next_position);
    __syncthreads();
  }
}

inline int resident_blocks(int threads_per_block) {
  int device = 0, sms = 0;
  cuda_check(cudaGetDevice(&device), "querying the device");
  cuda_check(cudaDeviceGetAttribute(&sms, cudaDevAttrMultiProcessorCount, device), "querying the SM count");
  return sms * std::max(1, 2048 / threads_per_block);
}

inline int grid_for(int64_t items, int block, int limit) {
  const int64_t tiles = (items + block - 1) / block;
  return static_cast<int>(std::max<int64_t>(1, std::min<int64_t>(tiles, limit)));
}

// Device time of the iterations' two passes (Policy::stage_timings): per iteration an event
// before the search, one between the search and the merges, one after the merges, summed when
// the loop is over (its last read of the loop state has waited for all of them).
class IterationEvents {
 public:
  IterationEvents(Context& ctx, bool on) : ctx_(ctx), on_(on) {}
  ~IterationEvents() {
    for (cudaEvent_t e : events_) cudaEventDestroy(e);
  }
  IterationEvents(const IterationEvents&) = delete;
  IterationEvents& operator=(const IterationEvents&) = delete;
  void mark() {
    if (!on_) return;
    if (events_.size() == events_.capacity()) events_.reserve(2 * events_.size() + 16);  // push_back cannot throw
    cudaEvent_t e;
    cuda_check(cudaEventCreate(&e), "timing the iterations");
    events_.push_back(e);
    cuda_check(cudaEventRecord(e, ctx_.stream), "timing the iterations");
  }
  void add_to(Timings& t) const {
    for (size_t k = 0; k + 2 < events_.size(); k += 3) {
      float search = 0, merges = 0;
      cuda_check(cudaEventElapsedTime(&search, events_[k], events_[k + 1]), "timing the iterations");
      cuda_check(cudaEventElapsedTime(&merges, events_[k + 1], events_[k + 2]), "timing the iterations");
      t.nearest_neighbours += search;
      t.mutual_merges_compaction += merges;
    }
  }

 private:
  Context& ctx_;
  bool on_;
  std::vector<cudaEvent_t> events_;
};

// The iterations from the first cluster array in `cur` (`next` is the other side of the double
// buffer); `timings`, when given, receives the device time of the search and of the merge pass.
inline IterationsResult iterate(Context& ctx, int32_t n, float s, const Config& config, const Policy& policy,
                                const NodeArrays& nodes, Cluster* cur, Cluster* next, Trace* trace,
                                const Progress& progress, Timings* timings) {
  IterationsResult result;
  result.batch_begin.push_back(n - 1);
  std::vector<Cluster> host_clusters;
  if (n == 1) return result;
  IterationEvents events(ctx, timings != nullptr);

  DeviceArray<int32_t> nn(n, ctx, "nearest neighbours");
  DeviceArray<uint64_t> tile_sums((n + kMergeBlock - 1) / kMergeBlock, ctx, "merge tile offsets");
  DeviceArray<int32_t> batch_begin(n, ctx, "iteration id ranges");
  DeviceArray<LoopState> state(1, ctx, "loop state");
  DeviceArray<float> distance;
  DeviceArray<int32_t> new_node, next_position;
  if (trace) {
    distance = DeviceArray<float>(n, ctx, "trace: distances");
    new_node = DeviceArray<int32_t>(n, ctx, "trace: new nodes");
    next_position = DeviceArray<int32_t>(n, ctx, "trace: next positions");
  }
  const LoopState initial{{n, 0}, {n - 1, 0}, 0, 0};
  upload(ctx, state.data(), &initial, 1);

  const int32_t radius = std::min(config.radius, n - 1);
  const size_t window_bytes = window_shared_bytes(kSearchBlock, radius);
  const bool window = policy.window_search && window_bytes <= kSharedLimit;
  const int search_limit = resident_blocks(kSearchBlock), merge_limit = resident_blocks(kMergeBlock);
  LoopState* st = state.data();

  int32_t known = n;  // the count the host last read: an upper bound of the current one
  int32_t t = 0, batch = trace ? 1 : std::max(1, policy.iterations_per_sync);
  LoopState host{};
  while (known > 1) {
    if (t > 2 * static_cast<int64_t>(n) + 128) throw DeviceError("internal error: the PLOC loop did not converge");
    for (int32_t k = 0; k < batch; ++k, ++t) {
      const int parity = t & 1;
      // &st->count[parity] without dereferencing a device pointer on the host
      const int32_t* count_ptr =
          reinterpret_cast<const int32_t*>(reinterpret_cast<const char*>(st) + offsetof(LoopState, count)) + parity;
      if (trace) {
        host_clusters.resize(known);
        download(ctx, host_clusters.data(), cur, known);
        for (const Cluster& c : host_clusters) trace->clusters.push_back(c.id);
      }
      // Iteration t's radius (the schedule); the window was sized for the largest. An enqueued
      // iteration past the last one exits at once, so its t (beyond the real count) is harmless.
      const int32_t r_t = std::min(config.radius_at(t), radius);
      events.mark();
      if (window)
        window_search_kernel<kSearchBlock><<<grid_for(known, kSearchBlock, search_limit), kSearchBlock, window_bytes,
                                             ctx.stream>>>(cur, s, count_ptr, r_t, config.ties, nn.data(),
                                                           distance.data());
      else
        direct_search_kernel<<<grid_for(known, kSearchBlock, search_limit), kSearchBlock, 0, ctx.stream>>>(
            cur, s, count_ptr, r_t, config.ties, nn.data(), distance.data());
      ctx.launched(window ? "nearest_neighbours: window search kernel" : "nearest_neighbours: direct search kernel");
      events.mark();
      mutual_merges_count_kernel<kMergeBlock>
          <<<grid_for(known, kMergeBlock, merge_limit), kMergeBlock, 0, ctx.stream>>>(st, parity, nn.data(),
                                                                                     tile_sums.data());
      ctx.launched("mutual_merges: flag count kernel");
      mutual_merges_scan_kernel<kMergeBlock><<<1, kScanBlock, 0, ctx.stream>>>(st, parity, tile_sums.data(),
                                                                               batch_begin.data());
      ctx.launched("mutual_merges: tile scan kernel");
      mutual_merges_compaction_kernel<kMergeBlock>
          <<<grid_for(known, kMergeBlock, merge_limit), kMergeBlock, 0, ctx.stream>>>(
              st, parity, nn.data(), tile_sums.data(), cur, next, nodes, new_node.data(), next_position.data());
      ctx.launched("mutual_merges+compaction kernel");
      events.mark();
      std::swap(cur, next);
      if (trace) {
        const size_t at = trace->nn.size();
        trace->nn.resize(at + known);
        trace->distance.resize(at + known);
        trace->new_node.resize(at + known);
        trace->next_position.resize(at + known);
        download(ctx, trace->nn.data() + at, nn.data(), known);
        download(ctx, trace->distance.data() + at, distance.data(), known);
        download(ctx, trace->new_node.data() + at, new_node.data(), known);
        download(ctx, trace->next_position.data() + at, next_position.data(), known);
        trace->offsets.push_back(static_cast<int64_t>(trace->clusters.size()));
      }
    }
    download(ctx, &host, st, 1);
    if (host.error) throw DeviceError("internal error: a PLOC iteration found no mutual pair");
    const int32_t now = host.count[t & 1];
    if (progress) progress(now);
    // Predict the iterations left from this batch's shrink rate: log(now) / log(1 / rate).
    if (!trace && now > 1 && now < known) {
      const double rate = std::pow(static_cast<double>(now) / known, 1.0 / batch);
      const double left = std::log(static_cast<double>(now)) / -std::log(std::min(rate, 0.999));
      batch = static_cast<int32_t>(std::max(1.0, std::min(64.0, std::ceil(left))));
    }
    known = now;
  }
  if (timings) events.add_to(*timings);
  result.iterations = host.iterations;
  if (host.next_free[t & 1] != 0) throw DeviceError("internal error: node ids not used up");
  std::vector<int32_t> begins(static_cast<size_t>(host.iterations));
  download(ctx, begins.data(), batch_begin.data(), begins.size());
  result.batch_begin.insert(result.batch_begin.end(), begins.begin(), begins.end());
  return result;
}

PLOC_DETAIL_END
