"""The planted bugs, each a text edit of the specification's source (applied only in memory).

Each mutant lists (module, old text, new text) edits; every occurrence of the old text in the
module is replaced, and a mutant whose old text is missing is reported "stale" by the runner
(the source moved on: update the text here). The bug is planted in the sequential and the
vectorized builds together, as a shared misunderstanding would be, so only oracles that do not
share the code can see it.
"""

from __future__ import annotations

from dataclasses import dataclass

SEQ, VEC, COL = "ploc.reference.spec.sequential", "ploc.reference.spec.vectorized", "ploc.reference.spec.collapse"
GEO, MOR = "ploc.reference.spec.geometry", "ploc.reference.spec.morton"
BVH, SCHEMA = "ploc.reference.spec.bvh", "ploc.reference.spec.schema.config"


@dataclass(frozen=True)
class Mutant:
    name: str
    what: str
    edits: tuple  # ((module, old, new), ...)


MUTANTS = [
    Mutant("search-lt-le", "`<` turned `<=` in the nearest-neighbour search", (
        (SEQ, "if best_key is None or key < best_key:", "if best_key is None or key <= best_key:"),
        (VEC, "better = d < best[targets]", "better = d <= best[targets]"))),
    Mutant("ct-ci-swapped", "c_T and c_I swapped in the collapse", (
        (COL, "c_t, c_i, max_leaf = F32(config.c_t), F32(config.c_i), config.max_leaf_size",
         "c_t, c_i, max_leaf = F32(config.c_i), F32(config.c_t), config.max_leaf_size"),)),
    Mutant("tie-parity-swapped", "robust ties: even i prefers i-1, odd i prefers i+1", (
        (SEQ, "preferred_side = 1 if i % 2 == 0 else -1", "preferred_side = 1 if i % 2 == 1 else -1"),
        (VEC, "even = slots % 2 == 0", "even = slots % 2 == 1"))),
    Mutant("window-one-wider", "the search window is r + 1 wide on each side", (
        (SEQ, "range(max(0, i - radius), min(len(boxes), i + radius + 1))",
         "range(max(0, i - radius - 1), min(len(boxes), i + radius + 2))"),
        (VEC, "reach = min(radius, c - 1)", "reach = min(radius + 1, c - 1)"))),
    Mutant("no-zero-canonicalisation", "the frame keeps a -0.0 centroid bound (make_frame)", (
        (MOR, "lo = np.asarray(centroid_lo, dtype=np.float32) + F32(0.0)",
         "lo = np.asarray(centroid_lo, dtype=np.float32)"),
        (MOR, "hi = np.asarray(centroid_hi, dtype=np.float32) + F32(0.0)",
         "hi = np.asarray(centroid_hi, dtype=np.float32)"))),
    Mutant("sa-no-dz-dx", "the dz*dx term dropped from the surface area", (
        (GEO, "return TWO * ((dx * dy + dy * dz) + dz * dx)", "return TWO * (dx * dy + dy * dz)"),)),
    # Five more of our own.
    Mutant("children-swapped", "a merge makes (nn(i), i) instead of (i, nn(i)): still a valid tree", (
        (SEQ, "self.left[node], self.right[node] = a, b", "self.left[node], self.right[node] = b, a"),
        (VEC, "left[ids], right[ids] = a, b", "left[ids], right[ids] = b, a"))),
    Mutant("leaf-cap-exclusive", "fixed leaf size k collapses only subtrees of fewer than k primitives", (
        (COL, "collapsible = (n <= max_leaf) if max_leaf", "collapsible = (n < max_leaf) if max_leaf"),)),
    Mutant("grow-warmup-2", "the grow schedule widens one iteration early", (
        (SCHEMA, "GROW_WARMUP = 3 ", "GROW_WARMUP = 2 "),)),
    Mutant("sort-unstable", "equal Morton codes sorted by descending index", (
        (SEQ, "key=lambda p: (codes[p], p))", "key=lambda p: (codes[p], -p))"),
        (VEC, "np.lexsort((np.arange(len(codes)), codes))", "np.lexsort((-np.arange(len(codes)), codes))"))),
    Mutant("interleave-z-first", "Morton bits interleaved z first instead of x first", (
        (MOR, "code |= ((cell >> b) & 1) << (m * b + (m - 1 - j))", "code |= ((cell >> b) & 1) << (m * b + j)"),
        (MOR, "return (spread_bits(q[:, 0]) << np.uint64(2)) | (spread_bits(q[:, 1]) << np.uint64(1)) | spread_bits(q[:, 2])",
         "return (spread_bits(q[:, 2]) << np.uint64(2)) | (spread_bits(q[:, 1]) << np.uint64(1)) | spread_bits(q[:, 0])"))),
    Mutant("frame-exponent-plus-one", "the frame scales the scene into [0.25, 0.5) instead of [0.5, 1)", (
        (GEO, "exponent = int(np.frexp(largest)[1])", "exponent = int(np.frexp(largest)[1]) + 1"),)),
    Mutant("nonflat-keeps-a-third", "morton_axes=nonflat: the spreading axes keep bits/3 bits each", (
        (MOR, "k = morton_bits // len(axes) if axes else 0", "k = morton_bits // 3 if axes else 0"),)),
    Mutant("extended-size-scale-halved", "extended codes: the box size quantised with one size bit fewer", (
        (MOR, "size_scale = quantisation_scale(box_size(d[0], d[1], d[2]), SIZE_BITS[morton_bits])",
         "size_scale = quantisation_scale(box_size(d[0], d[1], d[2]), SIZE_BITS[morton_bits] - 1)"),)),
    Mutant("quantisation-scale-minus-one", "cells scaled by (2^k - 1) / extent instead of 2^k / extent", (
        (MOR, "scale = F32(2.0**k) / extent", "scale = F32(2.0**k - 1) / extent"),)),
    # The reported metric: no build reads it, so only the SAH oracle can see these.
    Mutant("sah-root-area-twice", "the SAH cost divided by the root's surface area twice", (
        (BVH, "return total / root if root > 0", "return total / root / root if root > 0"),)),
    Mutant("sah-no-ct", "the SAH cost forgets c_T on the interior nodes", (
        (BVH, "math.fsum(c_t * area[~leaf])", "math.fsum(area[~leaf])"),)),
]

BY_NAME = {m.name: m for m in MUTANTS}
