"""The file boundary (the layer between the spec and the tools): reading and writing, and nothing else.

    limits.py    the declared limits of everything read, each overridable by its variable
    files.py     regular inputs only, bounded JSON, atomic writes that never replace an input
    signals.py   the section of a write that a signal may not split
    archive.py   the container of traces and BVH files: a zip of .npy arrays and a meta.json
    traces.py    trace and BVH files: load_trace, save_trace, load_bvh, save_bvh

It imports the spec's data model (Trace, Bvh, the errors) and numpy; the spec imports nothing from
here, so the algorithm and its data model stay free of I/O (a contract test checks it).
"""

from ploc.reference.io.traces import load_bvh, load_trace, save_bvh, save_trace

__all__ = ["load_bvh", "load_trace", "save_bvh", "save_trace"]
