"""Lesson 5: subtree collapsing.

Collapses PLOC's binary tree of the city scene with each leaf policy and reports what it bought
(SAH cost) and what it changed (nodes, leaves, leaf sizes); then reads one decision back from the
trace: the two costs of a node and why it became, or did not become, a leaf. Run it with
`ploc lesson run 5`.
"""

from __future__ import annotations

import numpy as np

from ploc.reference import Config, load_scene
from ploc.reference import build
from ploc.reference.spec.validate import validate
from ploc.reference.spec.collapse import STATE_INTERIOR, STATE_INVALID, STATE_LEAF

SCENE = "builtin:city"


def policies(spec: str = SCENE) -> list[dict]:
    scene = load_scene(spec)
    rows = []
    for leaves in ("1", "2", "4", "8", "adaptive"):
        result = build(scene, Config(leaves=leaves), impl="vectorized")
        assert validate(result.bvh, scene.boxes).valid
        sizes = result.bvh.count[result.bvh.is_leaf]
        rows.append(dict(leaves=leaves, nodes=result.bvh.node_count, leaf_count=result.bvh.leaf_count,
                         mean_leaf=float(sizes.mean()), largest_leaf=int(sizes.max()), sah=result.sah_cost()))
    return rows


# --8<-- [start:decision]
def explain_node(trace, v: int) -> str:
    """Read node v's collapse decision back from the trace (the collapse/* arrays)."""
    c = trace.collapse()
    left, right = trace.arrays["nodes/left"][v], trace.arrays["nodes/right"][v]
    verdict = "collapsible" if c["collapsible"][v] else "kept as an interior node"
    state = {STATE_INVALID: "invalid (below a leaf)", STATE_INTERIOR: "interior", STATE_LEAF: "a leaf"}
    return (f"node {v}: {c['primitives'][v]} primitives, SA {c['area'][v]:.6f}\n"
            f"    cost as one leaf       c_I·SA·n             = {c['cost_leaf'][v]:.6f}\n"
            f"    cost as interior node  c_T·SA + C(L) + C(R) = {c['cost_interior'][v]:.6f}"
            f"   (C(L) = {c['cost'][left]:.6f}, C(R) = {c['cost'][right]:.6f})\n"
            f"    -> {verdict}; in the final tree it is {state[int(c['state'][v])]}")
# --8<-- [end:decision]


def interesting_nodes(trace) -> tuple[int, int]:
    """A node that became a leaf with more than one primitive, and the interior node nearest the tie."""
    c = trace.collapse()
    leaf = np.flatnonzero((c["state"] == STATE_LEAF) & (c["primitives"] > 1))
    inner = np.flatnonzero((c["state"] == STATE_INTERIOR) & (c["primitives"] > 1))
    ratio = c["cost_interior"][inner] / c["cost_leaf"][inner]
    return int(leaf[np.argmax(c["primitives"][leaf])]), int(inner[np.argmin(np.abs(ratio - 1))])


def dearer_leaves(spec: str = "builtin:teaching", leaves: str = "4") -> tuple[int, int]:
    """Under a fixed policy: (interior nodes marked collapsible, those of them whose leaf is dearer
    than keeping them). C(v) in the trace is the cost of the option chosen, not the cheaper one."""
    c = build(load_scene(spec), Config(leaves=leaves), impl="vectorized", record=True).trace.collapse()
    interior = c["primitives"] > 1
    marked = interior & (c["collapsible"] > 0)
    dearer = marked & (c["cost_leaf"] > c["cost_interior"])
    assert np.array_equal(c["cost"][marked], c["cost_leaf"][marked])  # the chosen option's cost
    return int(marked.sum()), int(dearer.sum())


def main() -> None:
    print(f"{SCENE}: leaf policies (c_T = 3, c_I = 2)")
    print(f"  {'leaves':>8s} {'nodes':>6s} {'leaves':>7s} {'mean size':>9s} {'largest':>8s} {'SAH cost':>9s}")
    for row in policies():
        print(f"  {row['leaves']:>8s} {row['nodes']:6d} {row['leaf_count']:7d} {row['mean_leaf']:9.2f} "
              f"{row['largest_leaf']:8d} {row['sah']:9.2f}")
    trace = build(load_scene(SCENE), Config(leaves="adaptive"), impl="vectorized", record=True).trace
    counts = np.bincount(trace.collapse()["state"], minlength=3)
    print(f"adaptive: of {trace.primitives * 2 - 1} binary nodes, {counts[STATE_INTERIOR]} stay interior, "
          f"{counts[STATE_LEAF]} become leaves, {counts[STATE_INVALID]} vanish below them")
    for v in interesting_nodes(trace):
        print(explain_node(trace, v))
    marked, dearer = dearer_leaves()
    print(f"builtin:teaching, --leaves 4: {marked} interior nodes are collapsible, {dearer} of them although "
          "their leaf cost is the higher one (C(v) is then the leaf cost)")


if __name__ == "__main__":
    main()
