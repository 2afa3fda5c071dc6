"""Lesson 1: BVHs and the SAH cost.

Builds three binary BVHs over the same primitives (a balanced split of a shuffled order, a
balanced split of the Morton order, and PLOC), checks each with the validator every test uses,
and scores them with the SAH cost computed twice: by hand, as a loop over the nodes, and by the
reference (ploc.reference.spec.bvh.sah_cost). Run it with `ploc lesson run 1`.
"""

from __future__ import annotations

import numpy as np

from ploc.reference import Config, load_scene, sah_cost
from ploc.reference import build
from ploc.reference.spec.validate import validate
from ploc.reference.tools.build import primitive_boxes
from ploc.reference.spec.bvh import Bvh
from ploc.reference.spec.geometry import surface_area_f64


# --8<-- [start:sah]
def sah_by_hand(bvh: Bvh, c_t: float = 3.0, c_i: float = 2.0) -> float:
    """The SAH cost: every node is paid for in proportion to the chance a ray reaches it."""
    area = surface_area_f64(bvh.lo, bvh.hi)
    total = 0.0
    for v in range(bvh.node_count):
        if bvh.left[v] >= 0:                       # interior: one traversal step
            total += c_t * area[v]
        else:                                      # leaf: one intersection per primitive
            total += c_i * area[v] * bvh.count[v]
    return total / area[0]                         # P(reach v | hit the root) = SA(v) / SA(root)
# --8<-- [end:sah]


# --8<-- [start:median]
def median_split_tree(boxes: np.ndarray, order) -> Bvh:
    """A balanced binary BVH over the primitives in `order`: halve the list, recurse.

    Written in the canonical layout (reference/spec/bvh.py): a node is numbered before its children,
    so the root is 0 and every child has a larger index than its parent.
    """
    lo, hi, left, right, first, count, prims = [], [], [], [], [], [], []

    def node(items: list[int]) -> int:
        v = len(lo)
        for array, empty in ((lo, None), (hi, None), (left, -1), (right, -1), (first, -1), (count, 0)):
            array.append(empty)
        if len(items) == 1:
            first[v], count[v] = len(prims), 1
            prims.append(items[0])
            lo[v], hi[v] = boxes[items[0], 0], boxes[items[0], 1]
        else:
            a, b = node(items[: len(items) // 2]), node(items[len(items) // 2:])
            left[v], right[v] = a, b
            lo[v], hi[v] = np.minimum(lo[a], lo[b]), np.maximum(hi[a], hi[b])
        return v

    node(list(order))
    return Bvh(lo=np.array(lo), hi=np.array(hi), left=left, right=right, first=first, count=count, prims=prims)
# --8<-- [end:median]


def three_trees(spec: str) -> dict[str, Bvh]:
    scene = load_scene(spec)
    boxes = primitive_boxes(scene.primitives)
    ploc = build(scene, Config(radius=14), impl="vectorized", record=True)
    shuffled = np.random.default_rng(1).permutation(len(boxes))
    morton_order = ploc.trace.arrays["sort/order"]
    trees = {"balanced, shuffled order": median_split_tree(boxes, shuffled),
             "balanced, Morton order": median_split_tree(boxes, morton_order),
             "PLOC (r = 14)": ploc.bvh}
    for name, bvh in trees.items():
        verdict = validate(bvh, boxes)
        assert verdict.valid, f"{name}: {verdict}"
    return trees


def main() -> None:
    for spec in ("builtin:teaching", "builtin:city"):
        trees = three_trees(spec)
        print(f"{spec}: {trees['PLOC (r = 14)'].primitive_count} primitives, three valid binary BVHs")
        print(f"  {'tree':28s} {'SAH by hand':>12s} {'reference':>12s} {'depth':>6s}")
        for name, bvh in trees.items():
            by_hand, ref = sah_by_hand(bvh), sah_cost(bvh)
            assert abs(by_hand - ref) <= 1e-9 * ref, (by_hand, ref)
            print(f"  {name:28s} {by_hand:12.3f} {ref:12.3f} {bvh.depth():6d}")
        ploc = trees["PLOC (r = 14)"]
        area = surface_area_f64(ploc.lo, ploc.hi)
        l, r = ploc.left[0], ploc.right[0]
        print(f"  a ray that hits PLOC's root box enters its children with probability "
              f"{area[l] / area[0]:.2f} and {area[r] / area[0]:.2f}\n"
              "  (they need not sum to 1: a ray can miss both children, or enter both where they overlap)")


if __name__ == "__main__":
    main()
