"""The GL execution of PLOC (Meister and Bittner, TVCG 2018): the registry's `gl` build function.

The pipeline of reference/spec/sequential.py, each step's shaders named by the step
(ploc.reference.spec.steps; shaders/), all float32 arithmetic `precise` and in the reference's
order, so the tree is the reference's bit for bit. Per step (its timer key, then its shaders):

 1. boxes               boxes_frame_exponent, boxes_centroids (frame, centroid and scene bounds)
 2. morton_codes        morton_codes (the layout and the scales 2^k / extent from the host, below)
 3. sort                radix_histogram, scan_*, radix_scatter (sort.py); sort_leaf_clusters
 4. nearest_neighbours  nearest_neighbours                              (iterations.py)
    mutual_merges       mutual_merges, mutual_merges_scan
    mutual_merges+compaction   compaction (the merges' new nodes and the next array, one pass)
 5. collapse            collapse_*, scan_* (collapse.py), when leaves != 1

Every Config option of the specification is mirrored: both tie rules, every leaf mode, 30- and
63-bit codes, radius_schedule, morton_axes and morton_extended. The Config reaches the shaders
through uniforms.config_uniforms (uniforms named as its fields); which Config an execution
accepts is the registry's answer (reference/tools/executions.py), checked before a build.

Where it differs from the reference, and why: the one division of PLOC, the Morton scale
2^k / extent (and the size scale of extended codes), is done on the host with numpy float32
(ploc.reference.spec.morton.frame_for, which also chooses the code layout), because GLSL
division is not correctly rounded; that costs one read back of 120 bytes (the frame exponent,
the centroid bounds and the scene box) before the codes. Denormals: the frame, distance and
cost formulas produce subnormal floats for tiny coordinates (a coordinate 2^-130 of the scene's
largest one, or SA products of very thin boxes); GL allows drivers to flush them to zero, which
would change results. Mesa's llvmpipe keeps them (tests/test_gl.py checks tiny-coordinate
scenes), and reference/cli/programs/gl_device_check.py reports whether a vendor driver does
(context.denormals_preserved).
"""

from __future__ import annotations

import threading

import numpy as np

from ploc.reference.spec import morton
from ploc.reference.spec.config import Config
from ploc.reference.spec.errors import ConfigError, SceneError
from ploc.reference.spec.geometry import frame_scale
from ploc.reference.spec.result import BuildOutput, binary_bvh
from ploc.reference.spec.schema.gl_state import OFFSET, WORDS_TOTAL
from ploc.reference.spec.steps import TOTAL

from ploc.gpu.gl.collapse import collapse_gl
from ploc.gpu.gl.context import get_context
from ploc.gpu.gl.device import Device, groups
from ploc.gpu.gl.iterations import Iterations
from ploc.gpu.gl.scan import Scan
from ploc.gpu.gl.sort import TILE, radix_sort
from ploc.gpu.gl.timing import NO_TIMER, StageTimer
from ploc.gpu.gl.uniforms import config_uniforms


_devices: dict[int, tuple[object, Device]] = {}  # id(ctx) -> (ctx, its Device); ctx kept so ids are not reused
_build_lock = threading.Lock()  # one build at a time: a context is current on one thread only


def device_for(ctx) -> Device:
    entry = _devices.get(id(ctx))
    if entry is None or entry[0] is not ctx:
        entry = _devices[id(ctx)] = (ctx, Device(ctx))
    return entry[1]


def _from_ordered_bits(u: np.ndarray) -> np.ndarray:
    """Inverse of common.glsl's ordered_bits."""
    u = u.astype(np.uint32)
    raw = np.where(u & np.uint32(0x80000000), u & np.uint32(0x7FFFFFFF), ~u)
    return raw.astype(np.uint32).view(np.float32)


def morton_uniforms(frame: morton.MortonFrame) -> dict:
    """morton_codes.comp's uniforms: the layout morton.frame_for chose, floats as their bits."""
    axes, k = tuple(frame.axes), frame.bits
    size_bits = morton.SIZE_BITS[frame.morton_bits] if frame.extended else 0
    as_bits = lambda v: tuple(int(b) for b in np.asarray(v, np.float32).reshape(-1).view(np.uint32))  # noqa: E731
    return dict(axis_count=len(axes), axes=(axes + (0, 0, 0))[:3], cell_bits=k, frame_lo_bits=as_bits(frame.lo),
                scale_bits=as_bits(frame.scale), size_bits=size_bits,
                size_scale_bits=as_bits(frame.size_scale)[0],
                low_bits=3 * k - 6 * size_bits if frame.extended else 0)


def initial_state(n: int) -> np.ndarray:
    s = np.zeros(WORDS_TOTAL, np.uint32)
    s[OFFSET["CENTROID_LO"]:OFFSET["CENTROID_LO"] + 3] = 0xFFFFFFFF  # atomicMin's identity
    s[OFFSET["BOX_LO"]:OFFSET["BOX_LO"] + 3] = 0xFFFFFFFF
    s[OFFSET["COUNT"]] = n
    s[OFFSET["NEXT_FREE"]] = n - 1
    s[OFFSET["ARGS"]:OFFSET["ARGS"] + 3] = (groups(n) if n > 1 else 0, 1, 1)
    return s


def build_gl(boxes: np.ndarray, config: Config, record=None, progress=None, *, timer: StageTimer | None = None,
             backend: str | None = None) -> BuildOutput:
    uniforms = config_uniforms(config)  # first: a Config field GL cannot carry stops the build here
    boxes = np.ascontiguousarray(boxes, dtype=np.float32)
    n = len(boxes)
    if n == 0:
        raise SceneError("the gl execution needs at least one primitive, got 0")
    ctx = get_context(backend)
    timer = timer or NO_TIMER
    with _build_lock, ctx:
        device = device_for(ctx)
        try:
            with timer(TOTAL):
                out = _build(device, boxes, config, uniforms, record, progress, timer)
        finally:
            device.release()
    if timer.enabled:
        out.extra["stage_seconds"] = dict(timer.seconds)
    return out


def _build(d: Device, boxes: np.ndarray, config: Config, uniforms: dict, record, progress,
           timer: StageTimer) -> BuildOutput:
    n, m = len(boxes), 2 * len(boxes) - 1
    if groups(m) > d.max_groups:
        raise ConfigError(f"{n} primitives need {groups(m)} workgroups per dispatch, more than this GL driver's "
                          f"limit of {d.max_groups}; use another execution")
    state = d.buffer("state", data=initial_state(n))
    scan = Scan(d, max(m, 256 * groups(n, TILE)), state)

    # Step 1: boxes and centroids.
    with timer("boxes"):
        input_boxes = d.buffer("boxes", data=boxes)
        frame_boxes, centroids = d.buffer("frame boxes", 24 * n), d.buffer("centroids", 12 * n)
        d.run(d.kernel("boxes_frame_exponent.comp"), min(groups(6 * n), 64), {0: input_boxes, 1: state},
              n_values=6 * n)
        d.run(d.kernel("boxes_centroids.comp"), groups(n), {0: input_boxes, 1: state, 2: frame_boxes, 3: centroids},
              n=n)

    # Step 2: Morton codes, as (hi, lo) words, after the one read back of the bounds: the layout
    # and the scales are chosen on the host, by the specification's own function.
    with timer("morton_codes"):
        head = d.read(state, np.uint32, OFFSET["BOX_HI"] + 3)
        exponent = int(head[OFFSET["EXPONENT"]].view(np.int32))
        bounds = [_from_ordered_bits(head[OFFSET[w]:OFFSET[w] + 3])
                  for w in ("CENTROID_LO", "CENTROID_HI", "BOX_LO", "BOX_HI")]
        frame = morton.frame_for(config, *bounds)
        keys_lo, keys_hi, values = d.buffer("keys lo", 4 * n), d.buffer("keys hi", 4 * n), d.buffer("values", 4 * n)
        d.run(d.kernel("morton_codes.comp"), groups(n), {0: centroids, 1: keys_lo, 2: keys_hi, 3: values,
                                                          4: frame_boxes}, n=n, **morton_uniforms(frame))
    if record is not None:
        codes = d.read(keys_lo, np.uint32, n).astype(np.uint64)
        codes |= d.read(keys_hi, np.uint32, n).astype(np.uint64) << np.uint64(32)

    # Step 3: the stable sort by (code, index); the sorted primitives are the first clusters.
    with timer("sort"):
        order = radix_sort(d, scan, keys_lo, keys_hi, values, n, frame.morton_bits)[2]
        node_boxes, children = d.buffer("node boxes", 24 * m), d.buffer("children", 8 * m)
        clusters = [d.buffer("clusters (even iterations)", 32 * n), d.buffer("clusters (odd iterations)", 32 * n)]
        d.run(d.kernel("sort_leaf_clusters.comp"), groups(n), {0: order, 1: input_boxes, 2: frame_boxes,
                                                               3: node_boxes, 4: children, 5: clusters[0]}, n=n)
    if record is not None:
        record.morton(exponent, frame, codes, d.read(order, np.int32, n))

    # Step 4: iterate until one cluster remains.
    loop = Iterations(d, n, state, node_boxes, children, clusters)
    iterations = loop.run(config, record, progress, timer)
    final = d.read(state, np.uint32, 4, 4 * OFFSET["COUNT"])
    parity = iterations & 1
    if final[parity] != 1 or final[2 + parity] != 0:
        raise RuntimeError(f"GL build ended with {final[parity]} clusters and next free id {final[2 + parity]} "
                           f"after {iterations} iterations (expected 1 and 0): a driver or shader bug")

    tree = d.read(node_boxes, np.float32, 6 * m).reshape(m, 2, 3)  # the binary tree: part of "total" only
    links = d.read(children, np.int32, 2 * m).reshape(m, 2)
    sorted_prims = d.read(order, np.int32, n)
    binary = binary_bvh(tree[:, 0], tree[:, 1], links[:, 0], links[:, 1], sorted_prims)
    if record is not None:
        record.nodes(binary.lo, binary.hi, binary.left, binary.right)

    # Step 5: subtree collapsing.
    bvh = binary
    if config.collapses:
        bvh = collapse_gl(d, scan, state, node_boxes, children, order, loop.batch_args, loop.batch_range,
                          iterations, n, frame_scale(exponent), uniforms, record, timer)
    return BuildOutput(bvh=bvh, binary=binary, iterations=iterations, frame_exponent=exponent)
