"""Quality metrics of a BVH, whoever built it: the SAH cost, the Morton window's approximation
error (PLOC runs only) and the ray-cast cost from a closest-hit traversal checked against Embree.

- `sah`: the SAH cost with selectable constants (c_T = 3, c_I = 2 as in the paper by default).
- `window`: how often PLOC's windowed nearest neighbour is not the exact one, per iteration.
- `rays`: the fixed, seeded ray sets (camera rays and random rays).
- `triangle`: the watertight ray/triangle test (Woop, Benthin and Wald 2013).
- `traversal`: `trace_rays`, a numpy closest-hit traversal of the canonical BVH, and the costs.
- `agreement`: our hits against Embree's, ray by ray.
- `summary`: all of them for one build, as `ploc build --json` reports them.
"""
