"""The trace's arrays (format version 1, docs/trace-format.md): every array once, with its dtype,
its shape in the trace's sizes, the step (steps.py) that records it, and when it is present.

Sizes: N primitives, M = 2N - 1 binary nodes, K iterations, S entries over all iterations (the
sum of the cluster counts), B nodes of the final BVH. Per-iteration arrays are concatenated over
the iterations; iterations/offsets says where each begins.

Presence: "always"; "collapse" (all of them, or none: written when Config.leaves != "1");
"optional" (any writer may leave it out). reference/spec/trace.py checks and records traces by
this table; `make schemas` writes the debugger's copy (viz/egui/src/schema.rs).
"""

from __future__ import annotations

from dataclasses import dataclass

from ploc.reference.spec.steps import STEPS


FORMAT = "ploc-trace"  # meta.json "format"
VERSION = 1            # meta.json "version": the newest format this project writes and reads


@dataclass(frozen=True)
class Array:
    name: str
    dtype: str                    # numpy's dtype.str, little-endian: <i4, <f4, <u8, |u1, ...
    shape: tuple                  # each dimension an int or one of "N", "M", "K+1", "S", "B"
    step: str | None              # the step that records it (steps.py); None: the input or the result
    presence: str
    help: str

    @property
    def group(self) -> str:
        return self.name.split("/", 1)[0]

    @property
    def field(self) -> str:
        return self.name.split("/", 1)[1]


ARRAYS: tuple[Array, ...] = (
    Array("frame/exponent", "<i4", (1,), "boxes", "always", "E: the normalised frame scales by 2^-E (geometry.py)"),
    Array("morton/frame_lo", "<f4", (3,), "morton_codes", "always", "centroid bounds in the normalised frame, lo"),
    Array("morton/frame_hi", "<f4", (3,), "morton_codes", "always", "centroid bounds in the normalised frame, hi"),
    Array("morton/frame_scale", "<f4", (3,), "morton_codes", "always", "quantisation scale per axis (0 = flat axis)"),
    Array("morton/codes", "<u8", ("N",), "morton_codes", "always", "Morton code of each primitive, input order"),
    Array("sort/order", "<i4", ("N",), "sort", "always", "primitive indices sorted by (code, index)"),
    Array("nodes/lo", "<f4", ("M", 3), "mutual_merges", "always", "the binary tree's node boxes, lo"),
    Array("nodes/hi", "<f4", ("M", 3), "mutual_merges", "always", "the binary tree's node boxes, hi"),
    Array("nodes/left", "<i4", ("M",), "mutual_merges", "always", "left child (-1 for the N leaves at N-1 ..)"),
    Array("nodes/right", "<i4", ("M",), "mutual_merges", "always", "right child (-1 for the leaves)"),
    Array("iterations/offsets", "<i8", ("K+1",), "compaction", "always",
          "iteration k owns entries offsets[k] : offsets[k+1]"),
    Array("iterations/clusters", "<i4", ("S",), "compaction", "always", "the cluster array: node id per slot, at the start"),
    Array("iterations/nn", "<i4", ("S",), "nearest_neighbours", "always", "nearest neighbour of each slot (a slot index)"),
    Array("iterations/distance", "<f4", ("S",), "nearest_neighbours", "always",
          "d(i, nn(i)) = SA of the union, normalised frame"),
    Array("iterations/new_node", "<i4", ("S",), "mutual_merges", "always", "node id created at slot i by a merge, else -1"),
    Array("iterations/next_position", "<i4", ("S",), "compaction", "always", "slot in the next cluster array, -1 if emptied"),
    Array("collapse/primitives", "<i4", ("M",), "collapse", "collapse", "primitives below each binary node"),
    Array("collapse/area", "<f4", ("M",), "collapse", "collapse", "surface area of the node's box"),
    Array("collapse/cost_leaf", "<f4", ("M",), "collapse", "collapse", "SAH cost of the node as one leaf"),
    Array("collapse/cost_interior", "<f4", ("M",), "collapse", "collapse", "SAH cost as an interior node (inf for a primitive leaf)"),
    Array("collapse/cost", "<f4", ("M",), "collapse", "collapse", "the cost of the chosen option"),
    Array("collapse/collapsible", "|u1", ("M",), "collapse", "collapse", "1 when the subtree may become one leaf"),
    Array("collapse/state", "|u1", ("M",), "collapse", "collapse", "COLLAPSE_STATES: 0 invalid, 1 interior, 2 leaf"),
    Array("collapse/new_id", "<i4", ("M",), "collapse", "collapse", "the node's id in the final BVH (-1 for invalid nodes)"),
    Array("bvh/lo", "<f4", ("B", 3), None, "always", "the final canonical BVH (bvh.py): node boxes, lo"),
    Array("bvh/hi", "<f4", ("B", 3), None, "always", "node boxes, hi"),
    Array("bvh/left", "<i4", ("B",), None, "always", "left child, -1 for a leaf"),
    Array("bvh/right", "<i4", ("B",), None, "always", "right child, -1 for a leaf"),
    Array("bvh/first", "<i4", ("B",), None, "always", "a leaf's first entry in bvh/prims"),
    Array("bvh/count", "<i4", ("B",), None, "always", "a leaf's primitive count (0 for an interior node)"),
    Array("bvh/prims", "<i4", ("N",), None, "always", "primitive indices, leaf by leaf"),
    Array("scene/triangles", "<f4", ("N", 3, 3), None, "optional", "the input, for 3D views"),
)

# collapse/state's values: a node below a collapsed leaf, a kept interior node, a leaf of the BVH.
COLLAPSE_STATES = ("invalid", "interior", "leaf")
SIZES = ("N", "M", "K+1", "S", "B")
PRESENCE = ("always", "collapse", "optional")
BY_NAME = {a.name: a for a in ARRAYS}


def group(name: str) -> tuple[Array, ...]:
    """The arrays under `name/`, in table order (e.g. group("iterations"))."""
    return tuple(a for a in ARRAYS if a.group == name)


def shape(array: Array, n: int, k: int, s: int, b: int | None = None) -> tuple[int, ...]:
    """The array's shape for N = n primitives, K = k iterations, S = s entries, B = b BVH nodes."""
    sizes = {"N": n, "M": 2 * n - 1, "K+1": k + 1, "S": s, "B": b}
    return tuple(sizes[d] if isinstance(d, str) else d for d in array.shape)


def _check_table() -> None:
    for a in ARRAYS:
        assert a.step is None or a.step in STEPS, f"{a.name}: step {a.step!r} is not in steps.STEPS"
        assert a.presence in PRESENCE and all(isinstance(d, int) or d in SIZES for d in a.shape), a.name


_check_table()
