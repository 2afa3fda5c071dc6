"""Baseline builders: what PLOC is measured against, each writing the canonical BVH (bvh.py).

- `lbvh`: the linear BVH of Karras (HPG 2012) on PLOC's own Morton codes: the fastest, lowest
  quality end of the curve.
- `sweep`: a top-down full-sweep SAH builder: the quality reference of a greedy top-down build.
- `exact`: exact agglomerative clustering (Walter et al. 2008): always merge the globally closest
  pair, d = SA(union). The oracle PLOC approximates; for small scenes only (O(n^2)).

The other systems the PLOC paper compares with, and PLOC's successor, each at its paper's preset
(registered as hlbvh, atrbvh, aac-fast, aac-hq, hploc, hploc-sequential):
- `hlbvh`: HLBVH (Garanzha et al. 2011): LBVH below a cut of the top Morton bits, binned SAH
  over the coarse clusters above it.
- `atrbvh`: ATRBVH (Domingues and Pedrini 2015): LBVH, then passes of agglomerative treelet
  restructuring that keep a treelet only when its SAH cost falls.
- `aac`: AAC (Gu et al. 2013): a top-down Morton partition to small sets, then bottom-up greedy
  clustering that passes f(n) = c n^alpha clusters up; the fast and HQ presets.
- `hploc/`: H-PLOC (Benthin et al. 2024): PLOC's iterations inside LBVH's subtrees with a
  cluster budget; a sequential specification and a bit-equal numpy twin.
They share `hierarchy.py` (the sorted primitives and LBVH's radix tree with node ranges) and
`agglomerate.py` (greedy clustering of many small sets in lock-step).

They register in `reference/tools/executions.py` with kind="baseline": the equivalence tests do not
compare them with the reference (they build other trees on purpose); they are validated and
compared by quality. Each honours `Config.leaves` by running PLOC's own collapse on its binary
tree, so a leaf policy costs every builder the same. None records a trace: the trace format
describes PLOC's iterations, which these builders do not have.
"""
