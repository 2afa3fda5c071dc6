"""The tools around the specification (the tools layer of docs/design.md). They import the spec, never the reverse.

    build.py       the one entry point: plan, run a registered execution, time it
    plan.py        the build plan (docs/design.md §6): what a scene needs and why
    executions.py  the registry of executions and what each declares it supports
    scenes/        the loaders: built-in procedural scenes, shared meshes, OBJ/PLY/STL/glTF/.npy
    baselines/     the other builders PLOC is compared with (LBVH, sweep SAH, exact clustering, ...)
    metrics/       SAH, window error, ray-cast cost, agreement with Embree
    bench/         `ploc bench`: run time against error, side by side in one run
    stress/        the stress cases, hostile files and scale benchmarks
    embree.py      Embree's builders and ray queries (embreex), the independent reference
    refit.py       refitting a BVH to moved primitives
"""
