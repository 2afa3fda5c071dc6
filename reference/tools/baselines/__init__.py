"""Baseline builders: what PLOC is measured against, each writing the canonical BVH (bvh.py).

- `lbvh`: the linear BVH of Karras (HPG 2012) on PLOC's own Morton codes: the fastest, lowest
  quality end of the curve.
- `sweep`: a top-down full-sweep SAH builder: the quality reference of a greedy top-down build.
- `exact`: exact agglomerative clustering (Walter et al. 2008): always merge the globally closest
  pair, d = SA(union). The oracle PLOC approximates; for small scenes only (O(n^2)).

They register in `reference/executions.py` with kind="baseline": the equivalence tests do not
compare them with the reference (they build other trees on purpose); they are validated and
compared by quality. Each honours `Config.leaves` by running PLOC's own collapse on its binary
tree, so a leaf policy costs every builder the same. None records a trace: the trace format
describes PLOC's iterations, which these builders do not have.
"""
