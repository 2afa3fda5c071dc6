"""The rules a PLOC trace is verified against: a stable id, a level, a step and one sentence each.

The ids are part of the interface (`ploc verify --json`, the debugger's breakpoint, the docs):
never renumbered or reused; a rule that goes away leaves its id unused. The steps are the
vocabulary of ploc.reference.spec.steps, plus "input" and "bvh" for what lies around the steps.

The four levels, each including the ones below it:
    1 a valid BVH of the scene
    2 agglomerative clustering: every node the union of its children, each iteration merging
      disjoint pairs of the clusters it started from
    3 PLOC: nearest neighbours in the declared window under the declared distance and tie rule,
      exactly the mutual pairs merging, a compaction that keeps the slot order
    4 PLOC Lab's specification: float32 in the normalised frame, its Morton layout, tie rules,
      node ids and collapse, i.e. bit-identical to a fresh reference run
"""

from __future__ import annotations

from dataclasses import dataclass

LEVELS = {
    1: "a valid BVH of the scene",
    2: "agglomerative: every node the union of its children, disjoint pairs merged per iteration",
    3: "PLOC: nearest neighbours in the declared window, exactly the mutual pairs merge, order kept",
    4: "the specification: float32 in the normalised frame, its Morton codes, ties, ids and collapse",
}


@dataclass(frozen=True)
class Rule:
    id: str
    level: int
    step: str
    sentence: str


RULES = (
    Rule("bvh.tree", 1, "bvh", "The final BVH's child links form one tree rooted at node 0, each leaf naming a range of bvh/prims."),
    Rule("bvh.primitives", 1, "bvh", "Every primitive of the scene is in exactly one leaf of the final BVH."),
    Rule("bvh.leaf_boxes", 1, "bvh", "Every leaf's box encloses the boxes of its primitives."),
    Rule("bvh.enclose", 1, "bvh", "Every interior node's box encloses its children's boxes."),
    Rule("tree.leaves", 2, "sort", "Leaf N-1+i of the binary tree holds the box of the i-th primitive of the sort, bit for bit."),
    Rule("tree.union", 2, "mutual_merges", "Every interior node's box is the union (min and max) of its children's boxes, bit for bit."),
    Rule("merge.disjoint", 2, "mutual_merges", "A merge joins two distinct clusters of its iteration, and no cluster takes part in two merges."),
    Rule("iteration.clusters", 2, "compaction", "Each iteration starts from the clusters the previous one left: every merged pair replaced by its new node, every other cluster kept."),
    Rule("run.root", 2, "compaction", "The run ends with one cluster, the root, and makes each interior node exactly once."),
    Rule("bvh.from_tree", 2, "collapse", "The final BVH is the binary tree with some subtrees collapsed into leaves (one leaf per primitive without a collapse)."),
    Rule("sort.codes", 3, "sort", "The sort orders the primitives by their recorded Morton codes (non-decreasing)."),
    Rule("nn.window", 3, "nearest_neighbours", "Each cluster's nearest neighbour is another slot within the declared radius of it."),
    Rule("nn.distance", 3, "nearest_neighbours", "The recorded distance is the declared distance (the surface area of the union) to the recorded neighbour."),
    Rule("nn.minimum", 3, "nearest_neighbours", "No slot in the window is nearer than the recorded neighbour; equal distances are decided by the declared tie rule."),
    Rule("merge.mutual", 3, "mutual_merges", "Exactly the mutual pairs (nn(nn(i)) = i) merge, the new node recorded at the lower slot."),
    Rule("run.progress", 3, "mutual_merges", "Every iteration merges at least one mutual pair."),
    Rule("compaction.order", 3, "compaction", "The compaction keeps the surviving clusters in slot order, each merged node in its pair's lower slot."),
    Rule("tree.matches_merges", 3, "mutual_merges", "The recorded binary tree is the one the recorded merges make."),
    Rule("collapse.leaf_size", 3, "collapse", "With a fixed leaf size k, no final leaf holds more than k primitives."),
    Rule("frame.exponent", 4, "boxes", "The normalised frame's exponent E puts max|x| * 2^-E in [0.5, 1) (clamped to +-126, 0 for all zeros)."),
    Rule("frame.bounds", 4, "morton_codes", "The frame's bounds are the float32 min and max of the centroids lo*0.5 + hi*0.5, a -0.0 written as +0.0."),
    Rule("morton.scale", 4, "morton_codes", "The quantisation scale is 2^k / extent per axis in float32, 0 for a flat axis."),
    Rule("morton.codes", 4, "morton_codes", "Each Morton code is the specification's layout of the quantised centroid, x first."),
    Rule("sort.index_ties", 4, "sort", "Equal Morton codes are sorted by primitive index."),
    Rule("nn.float32", 4, "nearest_neighbours", "Distances are the float32 surface area 2*((dx*dy + dy*dz) + dz*dx) in the normalised frame, ties by the Config's rule."),
    Rule("merge.ids", 4, "mutual_merges", "Iteration k's m merges take the ids next-m .. next-1 in slot order, counting down from N-2 to the root 0."),
    Rule("merge.children", 4, "mutual_merges", "A merge at slot i makes the node (clusters[i], clusters[nn(i)]): left, then right."),
    Rule("collapse.costs", 4, "collapse", "The collapse's sizes, areas, SAH costs, decisions, states and ids follow the specification's float32 formulas."),
    Rule("bvh.canonical", 4, "bvh", "The final BVH is the canonical layout of the collapsed tree, array for array."),
    Rule("reference.identical", 4, "input", "A fresh reference run of the scene with the trace's Config records the same trace, bit for bit (ploc compare)."),
)

BY_ID = {r.id: r for r in RULES}


def rule(rule_id: str) -> Rule:
    return BY_ID[rule_id]
