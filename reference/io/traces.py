"""Trace and BVH files: the data model's arrays in the archive container (archive.py).

The spec's `Trace` and `Bvh` are plain arrays and do no I/O; these functions read and write their
files. Every read is checked against the format before anything uses the arrays (a TraceError
names the file and the first bad entry); every write is atomic (files.atomic_path).
"""

from __future__ import annotations

import os
from pathlib import Path

from ploc.reference.io.archive import read_archive, write_archive
from ploc.reference.spec.bvh import ARRAYS as BVH_ARRAYS
from ploc.reference.spec.bvh import Bvh, check_bvh_arrays
from ploc.reference.spec.errors import TraceError
from ploc.reference.spec.trace import FORMAT, VERSION, Trace, check_trace

BVH_FORMAT = "ploc-bvh"
BVH_VERSION = 1


def save_trace(trace: Trace, path: str | os.PathLike) -> Path:
    """Write `trace` to `path` (a zip of .npy members and meta.json); returns the path written."""
    return write_archive(path, trace.meta, trace.arrays)


def load_trace(path: str | os.PathLike) -> Trace:
    """Read and check a trace file: any TraceError names the file and the first bad entry."""
    meta, arrays = read_archive(path, FORMAT, VERSION)
    check_trace(meta, arrays, os.fspath(path))
    return Trace(meta, arrays)


def save_bvh(path: str | os.PathLike, bvh: Bvh, meta: dict | None = None) -> Path:
    """Write a BVH file: the canonical arrays plus meta (config, digest, execution)."""
    meta = dict(meta or {}, format=BVH_FORMAT, version=BVH_VERSION, digest=bvh.digest(),
                primitives=bvh.primitive_count, nodes=bvh.node_count)
    return write_archive(path, meta, bvh.arrays())


def load_bvh(path: str | os.PathLike) -> tuple[Bvh, dict]:
    """Read and check a BVH file; returns the tree and its meta."""
    meta, arrays = read_archive(path, BVH_FORMAT, BVH_VERSION)
    missing = [name for name, _ in BVH_ARRAYS if name not in arrays]
    if missing:
        raise TraceError(f"{path}: BVH file lacks arrays {', '.join(missing)}")
    check_bvh_arrays(arrays, str(path))
    return Bvh.from_arrays(arrays), meta
