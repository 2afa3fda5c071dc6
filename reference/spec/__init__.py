"""The specification and the data model (the bottom layer, docs/design.md): what every execution must agree on.

    geometry.py    the float32 formulas, one evaluation order each, and the normalised frame
    morton.py      Morton codes: the frame, quantisation, interleaving, and the code layouts
    steps.py       the names of the algorithm's steps, shared by every execution, view and lesson
    sequential.py  PLOC in plain loops, one function per step of Algorithm 1: the specification
    vectorized.py  its numpy twin, one array operation per step (the map to the GPU kernels)
    collapse.py    subtree collapsing, sequential and vectorized
    config.py      the one Config, and what each field costs and buys
    bvh.py, result.py  the canonical BVH and what an execution returns
    trace.py       the recorded run: its arrays, their schema check, the recorder (files: ploc.reference.io)
    validate.py, compare.py  the validator and the first-divergence comparison of two traces
    scene.py       the scene contract: `Scene` and `check_primitives`
    errors.py      the error types every layer raises
Nothing here does I/O or imports the file boundary, a tool, an execution, a visualizer or a lesson
(a contract test checks it).
"""

__version__ = "0.1.0"  # the project version; ploc.reference re-exports it
