"""H-PLOC: hierarchical PLOC (Benthin, Meister, Barczak, Mehalwal, Tsakok and Kensler, "H-PLOC:
Hierarchical parallel locally-ordered clustering for bounding volume hierarchy construction",
HPG 2024), as its own algorithm beside PLOC.

PLOC iterates over the whole cluster array until one cluster remains. H-PLOC walks LBVH's radix
tree bottom up instead (one pass, Apetrei's traversal on a GPU) and runs PLOC's iterations inside
each subtree: at a node, the clusters its two children left behind (left child's, then right
child's, in Morton order) are merged by PLOC iterations (nearest neighbour in a window of radius
r, mutual merges, compaction) until at most `budget` clusters remain (the paper's merging
threshold: half a 32-lane warp, 16); the root merges down to one. A subtree of at most `budget`
primitives never merges, so its clusters are its primitives.

    sequential.py   the specification: plain loops over the tree and over clusters, PLOC's own
                    sequential steps (ploc.reference.spec.sequential) inside each subtree
    vectorized.py   the numpy twin: every node of one height in lock-step, one array operation
                    per step; bit-equal to the specification (tests/test_baselines_paper.py)

Both use `Config.radius` and `Config.ties` exactly as PLOC does (the GPU code's key packs the
distance with the offset and parity, which is PLOC's robust rule). With budget and radius both
at least n, only the root merges and its window holds every cluster: PLOC with r >= n - 1, i.e.
exact agglomerative clustering on tie-free scenes; with budget >= n alone, H-PLOC builds PLOC's
tree at the same radius. The tests check both. No trace: the trace format records PLOC's global
iterations, which H-PLOC does not have.
"""

from ploc.reference.spec.errors import ConfigError

BUDGET = 16  # the paper's merging threshold: half of a 32-lane warp


def check(config, budget: int) -> None:
    if budget < 1:
        raise ConfigError(f"H-PLOC needs a cluster budget >= 1, got {budget}")
    if config.radius_schedule != "fixed":
        raise ConfigError("H-PLOC searches with a fixed radius; radius_schedule='grow' is PLOC's option")
