"""Step 4: the PLOC iterations, nearest-neighbour search, mutual merges and compaction, until one
cluster remains (reference/spec/sequential.py's loop).

Per iteration four dispatches, timed under the step they do: nearest_neighbours.comp
("nearest_neighbours"), mutual_merges.comp and mutual_merges_scan.comp (one workgroup;
"mutual_merges": the merge flags, the new ids and the next count) and compaction.comp
("mutual_merges+compaction": the new nodes and the next cluster array in one pass, as CUDA's
mutual_merge_and_compaction). The cluster count never leaves the GPU: mutual_merges_scan
writes the next iteration's indirect dispatch arguments, so the host issues iterations without
reading anything back, and issues them in rounds of READBACK_EVERY, reading the count (4 bytes)
after each round to decide whether to go on. Iterations past the last one dispatch zero
workgroups and change nothing. Cluster arrays alternate between two buffers by iteration parity.

A debug build (a TraceRecorder given) reads the iteration's arrays back after every iteration
and records them exactly as sequential.py does.
"""

from __future__ import annotations

import numpy as np

from ploc.reference.spec.schema.gl_state import OFFSET
from ploc.reference.spec.steps import fused

from ploc.gpu.gl.device import WG, Device, groups
from ploc.gpu.gl.timing import NO_TIMER
from ploc.gpu.gl.uniforms import config_uniforms

# Iterations issued between two reads of the cluster count: the host must read it sometimes to
# stop (the iteration count is unknown, up to N - 1), but never needs it to issue an iteration.
# A read waits for everything issued, so on a GPU each one idles the GPU for a round trip; an
# iteration issued after the last costs four empty dispatches. On llvmpipe, which runs each
# dispatch to completion as it is issued, a read costs ~1 us and an empty iteration ~40 us, both
# noise beside a ~7 ms iteration of bunny (docs/benchmarks-gl.md): a read per iteration is not
# needed there, and 8 keeps the reads few on a GPU while wasting at most 7 empty iterations.
READBACK_EVERY = 8

# Window sizes (in boxes) compiled for the shared-memory search: the smallest class >= r is used.
SHARED_RADII = (16, 64, 256, 512)  # 512: (256 + 1024) boxes x 24 bytes = 30 KB of shared memory
MERGES_AND_COMPACTION = fused("mutual_merges", "compaction")  # compaction.comp's pass

S_COUNT, S_ITERATIONS, S_ARGS = OFFSET["COUNT"], OFFSET["ITERATIONS"], OFFSET["ARGS"]  # state.glsl's words
CLUSTER = np.dtype([("box", "<f4", 6), ("node", "<i4"), ("unused", "<i4")])  # cluster.glsl


def search_kernel(device: Device, radius: int):
    for limit in SHARED_RADII:
        if radius <= limit:
            return device.kernel("nearest_neighbours.comp", WINDOW_CAPACITY=WG + 2 * limit)
    return device.kernel("nearest_neighbours.comp", WINDOW_IN_BUFFER=1)


class Iterations:
    def __init__(self, device: Device, n: int, state, node_boxes, children, clusters: list) -> None:
        d = self.device = device
        self.n, self.state, self.node_boxes, self.children, self.clusters = n, state, node_boxes, children, clusters
        self.nn = d.buffer("nearest neighbours", 4 * n)
        self.dist = d.buffer("distances", 4 * n)
        self.block_sums = d.buffer("merge block sums", 8 * groups(n))
        batches = max(n - 1, 1)  # at most N-1 iterations (one merge each)
        self.batch_args = d.buffer("batch dispatch arguments", 12 * batches)
        self.batch_range = d.buffer("batch ranges", 8 * batches)
        self.record_buf = None

    def run(self, config, record=None, progress=None, timer=NO_TIMER) -> int:
        """Iterate until one cluster is left; returns the number of iterations."""
        if record is not None:
            self.record_buf = self.device.buffer("trace: new node and next position", 8 * self.n)
        k, count = 0, self.n
        while count > 1:
            for _ in range(1 if record is not None else READBACK_EVERY):  # one round
                self.issue(k, config, record is not None, timer)
                if record is not None:
                    self._record(record, self.clusters[k & 1], count)
                k += 1
            count = self.cluster_count(k)  # part of "total" only: it belongs to no step
            if progress is not None:
                progress(count)
        return int(self.device.read(self.state, np.uint32, 1, 4 * S_ITERATIONS)[0])

    def cluster_count(self, k: int) -> int:
        """The cluster count at the start of iteration k: the one read back of the loop."""
        return int(self.device.read(self.state, np.uint32, 1, 4 * (S_COUNT + (k & 1)))[0])

    def issue(self, k: int, config, recording: bool = False, timer=NO_TIMER) -> None:
        """Dispatch iteration k; nothing is read back (the counts stay on the GPU)."""
        d = self.device
        # Config.radius_schedule: iteration k searches with config.radius_at(k) <= config.radius (the
        # host counts the iterations it issues; those after the last one do nothing, whatever r).
        uniforms = config_uniforms(config, k)
        search = search_kernel(d, config.radius)
        flags, scan = d.kernel("mutual_merges.comp"), d.kernel("mutual_merges_scan.comp")
        compaction = d.kernel("compaction.comp", **({"RECORD": 1} if recording else {}))
        parity = k & 1
        here, there = self.clusters[parity], self.clusters[1 - parity]
        args = 4 * (S_ARGS + 3 * parity)
        with timer("nearest_neighbours"):
            d.run_indirect(search, self.state, args, {0: self.state, 1: here, 2: self.nn, 3: self.dist},
                           config=uniforms, parity=parity)
        with timer("mutual_merges"):
            d.run_indirect(flags, self.state, args, {0: self.state, 2: self.nn, 4: self.block_sums}, parity=parity)
            d.run(scan, 1, {0: self.state, 4: self.block_sums, 5: self.batch_args, 6: self.batch_range},
                  parity=parity)
        with timer(MERGES_AND_COMPACTION):
            buffers = {0: self.state, 1: here, 2: self.nn, 3: there, 4: self.block_sums, 5: self.node_boxes,
                       6: self.children}
            if recording:
                buffers[7] = self.record_buf
            d.run_indirect(compaction, self.state, args, buffers, parity=parity)

    def _record(self, record, clusters, c: int) -> None:
        d = self.device
        nodes = d.read(clusters, CLUSTER, c)["node"]
        links = d.read(self.record_buf, np.int32, 2 * c).reshape(c, 2)
        record.iteration(nodes, d.read(self.nn, np.int32, c), d.read(self.dist, np.float32, c),
                         links[:, 0], links[:, 1])
