"""The generic exclusive prefix scan of uvec2 values (scan_reduce, scan_blocks, scan_apply).

Three dispatches, none waiting on another workgroup (GL promises no forward progress between
workgroups, so no decoupled look-back): each block of 1024 values is reduced, one workgroup scans
the block sums with a running carry, and each block scans again from its offset. Integer sums,
so the result is exact and deterministic. Used by the radix sort (the digit histograms) and the
collapse (new node indices and leaf ranges); the PLOC iterations have their own fused version
(mutual_merges, mutual_merges_scan, compaction) whose length stays on the GPU.
"""

from __future__ import annotations

from ploc.gpu.gl.device import WG, Device, groups

ITEMS = 4             # values per invocation, as in scan_reduce.comp and scan_apply.comp
BLOCK = WG * ITEMS    # values per workgroup


class Scan:
    def __init__(self, device: Device, capacity: int, state) -> None:
        self.device = device
        self.state = state
        self.block_sums = device.buffer("scan block sums", 8 * groups(capacity, BLOCK))

    def exclusive(self, values, scanned, n: int) -> None:
        """scanned[i] = sum of values[:i] (uvec2); the total lands in the state buffer's S_TOTAL."""
        d = self.device
        blocks = groups(n, BLOCK)
        d.run(d.kernel("scan_reduce.comp"), blocks, {0: values, 1: self.block_sums}, n=n)
        d.run(d.kernel("scan_blocks.comp"), 1, {1: self.block_sums, 2: self.state}, blocks=blocks)
        d.run(d.kernel("scan_apply.comp"), blocks, {0: values, 1: self.block_sums, 3: scanned}, n=n)
