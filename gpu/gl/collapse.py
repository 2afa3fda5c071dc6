"""Step 5: subtree collapsing on the GPU (reference/spec/collapse.py, the vectorized form's batches).

The nodes one PLOC iteration created form one batch, a contiguous id range that
mutual_merges_scan recorded with its indirect dispatch arguments; children lie in earlier
batches or among the primitives' leaves. So: collapse_init for every node (areas; primitive
leaves), collapse_costs batch by batch in creation order (bottom-up), collapse_states in reverse
order (top-down states, left-to-right starts, owning leaves), then one prefix scan over (kept,
leaf size) and collapse_write, which compacts the nodes and places each primitive in its leaf's
range. All of it, the read back included, is timed as the one step "collapse".
"""

from __future__ import annotations

import numpy as np

from ploc.reference.spec.bvh import Bvh
from ploc.reference.spec.geometry import F32
from ploc.reference.spec.schema.gl_state import OFFSET

from ploc.gpu.gl.device import Device, groups
from ploc.gpu.gl.scan import Scan
from ploc.gpu.gl.timing import NO_TIMER

S_TOTAL = OFFSET["TOTAL"]  # state.glsl's word
COLLAPSE_NODE = np.dtype([("primitives", "<u4"), ("area", "<f4"), ("cost_leaf", "<f4"), ("cost_interior", "<f4"),
                          ("cost", "<f4"), ("collapsible", "<u4"), ("state", "<u4"), ("start", "<i4"),
                          ("leaf_of", "<i4"), ("new_id", "<i4")])  # collapse_node.glsl


def bits(value) -> int:
    return int(np.asarray(F32(value)).view(np.uint32))


def collapse_gl(device: Device, scan: Scan, state, node_boxes, children, order, batch_args, batch_range,
                batches: int, n: int, scale: np.float32, uniforms: dict, record=None, timer=NO_TIMER) -> Bvh:
    """The collapsed BVH of the binary tree in (node_boxes, children); `uniforms` is
    uniforms.config_uniforms(config): c_t, c_i and leaves reach the shaders by those names."""
    d = device
    m = 2 * n - 1
    nodes = d.buffer("collapse nodes", COLLAPSE_NODE.itemsize * m)
    flags = d.buffer("collapse flags", 8 * m)
    scanned = d.buffer("collapse scan", 8 * m)
    out_boxes, out_links = d.buffer("bvh boxes", 24 * m), d.buffer("bvh links", 16 * m)
    out_prims = d.buffer("bvh prims", 4 * n)
    with timer("collapse"):
        d.run(d.kernel("collapse_init.comp"), groups(m), {0: node_boxes, 1: children, 2: nodes},
              config=uniforms, m=m, scale_bits=bits(scale))
        costs = d.kernel("collapse_costs.comp")  # bottom-up, batch by batch
        for k in range(batches):
            d.run_indirect(costs, batch_args, 12 * k, {1: children, 2: nodes, 3: batch_range}, config=uniforms,
                           batch=k)
        states = d.kernel("collapse_states.comp")  # top-down
        for k in reversed(range(batches)):
            d.run_indirect(states, batch_args, 12 * k, {1: children, 2: nodes, 3: batch_range}, batch=k)
        d.run(d.kernel("collapse_flags.comp"), groups(m), {2: nodes, 4: flags}, m=m)  # the collapse's compaction
        scan.exclusive(flags, scanned, m)
        d.run(d.kernel("collapse_write.comp"), groups(m), {0: node_boxes, 1: children, 2: nodes, 3: scanned,
                                                            4: order, 5: out_boxes, 6: out_links, 7: out_prims},
              m=m, n=n)
        kept = int(d.read(state, np.uint32, 1, 4 * S_TOTAL)[0])
        boxes = d.read(out_boxes, np.float32, 6 * kept).reshape(kept, 2, 3)
        links = d.read(out_links, np.int32, 4 * kept).reshape(kept, 4)
        prims = d.read(out_prims, np.int32, n)
        if record is not None:
            per_node = d.read(nodes, COLLAPSE_NODE, m)
            record.collapse(**{f: per_node[f] for f in ("primitives", "area", "cost_leaf", "cost_interior", "cost",
                                                        "collapsible", "state", "new_id")})
    return Bvh(lo=boxes[:, 0], hi=boxes[:, 1], left=links[:, 0], right=links[:, 1], first=links[:, 2],
               count=links[:, 3], prims=prims)
