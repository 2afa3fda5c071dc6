// The compaction scan of the collapse: for each kept node its new id (the number of kept nodes
// before it) and, packed beside it, the sum of a value (the leaf sizes) over the kept nodes before.
//
// CUDA: one exclusive scan of uint64 (kept << 32 | value) per node, Thrust's scan (CUB's decoupled
// look-back) on the stream; node v's prefix is scan[v].
// Native: the ranks of a bitmask. Each 64-node block keeps one bit per node (kept or not) and the
// count of kept nodes in its tile before it; each tile of kScanTile nodes its (kept, value) offset:
//
//   node        0 1 2 3 4 5 6 7 | 8 ...      (blocks of 4 drawn, of 64 in the code)
//   kept        1 1 0 1 0 0 1 1 | 1
//   block       [ 1101 ][ 0011 ]  block prefix 0, 3 (within the tile)
//   rank(7) = tile offset 0 + block prefix 3 + popcount(block bits below node 7: 001) = 4
//
// so a rank is three loads (from arrays of m/64 and m/8192 entries, which stay in cache) and a
// popcount, and the compaction need not write an id per node and read it back by gather. The
// ranks are built in one pass over the nodes, tiles in parallel; the tile offsets are a short
// sequential scan of the tile totals.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include <thrust/iterator/counting_iterator.h>
#include <thrust/iterator/transform_iterator.h>
#include <thrust/scan.h>

#include "context.h"

PLOC_DETAIL_BEGIN

#if PLOC_CUDA
// Zero past the end, so a scan of n + 1 elements leaves the total in out[n].
template <class Value>
struct Guarded {
  Value value;
  int64_t n;
  PLOC_HD uint64_t operator()(int64_t i) const { return i < n ? value(i) : 0; }
};

// out[i] = value(0) + ... + value(i - 1) for i <= n (out holds n + 1 entries); returns the total.
// `value` is a PLOC_HD functor of the index; `what` names the pass (Context::launched).
template <class Value>
uint64_t exclusive_scan(Context& ctx, const char* what, Value value, int64_t n, uint64_t* out) {
  auto in = thrust::make_transform_iterator(thrust::counting_iterator<int64_t>(0), Guarded<Value>{value, n});
  thrust::exclusive_scan(ctx.exec(), in, in + n + 1, out, uint64_t{0});
  ctx.launched(what);
  uint64_t total = 0;
  download(ctx, &total, out + n, 1);
  return total;
}
#else
constexpr int32_t kScanTile = 8192;
constexpr int32_t kBlocksPerTile = kScanTile / 64;

inline int popcount64(uint64_t x) { return __builtin_popcountll(x); }
inline int lowest_bit(uint64_t x) { return __builtin_ctzll(x); }

// The bits and value sum of one block: `block(b)` of the functor BitRanks is built from.
struct BlockBits {
  uint64_t kept;  // bit k: element 64·b + k is kept
  uint64_t sum;   // the kept elements' values, summed
};

// The scan as ranks of a bitmask (head comment), over `n` elements in blocks of 64; `block(b)`
// gives block b's BlockBits (the values' total must fit 32 bits), the blocks of a tile in order.
class BitRanks {
 public:
  template <class Block>
  BitRanks(Context& ctx, const char* what, int64_t n, Block block)
      : tiles_((n + kScanTile - 1) / kScanTile), words_(tiles_ * kBlocksPerTile, ctx, what),
        block_prefix_(tiles_ * kBlocksPerTile, ctx, what), offsets_(static_cast<size_t>(tiles_) + 1) {
    for_each_index(ctx, what, 0, tiles_, Build<Block>{this, block}, 1, n);
    uint64_t total = 0;
    for (int64_t t = 0; t < tiles_; ++t) {
      const uint64_t sum = offsets_[t];
      offsets_[t] = total;
      total += sum;
    }
    offsets_[tiles_] = total;
  }

  int64_t tiles() const { return tiles_; }
  // Kept elements before tile t in the high 32 bits, the sum of their values in the low 32.
  uint64_t tile_offset(int64_t t) const { return offsets_[t]; }
  uint64_t total() const { return offsets_[tiles_]; }
  // The kept bits of elements 64·b ... 64·b + 63.
  uint64_t word(int64_t b) const { return words_.data()[b]; }
  // Kept elements before i (i itself kept or not).
  int32_t rank(int64_t i) const {
    const int64_t b = i >> 6;
    const uint64_t below = words_.data()[b] & ((uint64_t(1) << (i & 63)) - 1);
    return static_cast<int32_t>(offsets_[i / kScanTile] >> 32) + block_prefix_.data()[b] + popcount64(below);
  }

 private:
  template <class Block>
  struct Build {
    BitRanks* r;
    Block block;
    void operator()(int64_t t) const {
      uint64_t count = 0, sum = 0;
      for (int64_t b = t * kBlocksPerTile; b < (t + 1) * kBlocksPerTile; ++b) {
        const BlockBits bits = block(b);
        r->words_.data()[b] = bits.kept;
        r->block_prefix_.data()[b] = static_cast<int32_t>(count);
        count += popcount64(bits.kept);
        sum += bits.sum;
      }
      r->offsets_[t] = (count << 32) + sum;
    }
  };

  int64_t tiles_;
  DeviceArray<uint64_t> words_;
  DeviceArray<int32_t> block_prefix_;  // kept elements of the block's tile before the block
  std::vector<uint64_t> offsets_;      // per tile, then the total
};
#endif

PLOC_DETAIL_END
