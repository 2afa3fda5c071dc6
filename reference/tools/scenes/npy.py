""".npy primitive arrays: float32 (N, 3, 3) triangles or (N, 2, 3) boxes, and (F, N, 3|2, 3) frames.

The header is parsed by numpy's own parser, bounded (numpy's 10000 bytes), never with pickle; the
data it declares is checked against the file size (a truncated file is named truncated, whatever
its shape) and the limits before a byte of it is read.
"""

from __future__ import annotations

import math
import tokenize
import warnings
from pathlib import Path

import numpy as np

from ploc.reference.io.limits import MAX_PRIMITIVES, NPY_MAX_HEADER_BYTES
from ploc.reference.spec.errors import SceneError
from ploc.reference.spec.scene import check_layout


def npy_header(file: Path, source: str) -> tuple[np.dtype, tuple[int, ...], int]:
    """(dtype, shape, offset of the data) of a .npy file whose data is all there."""
    fmt = np.lib.format
    with open(file, "rb") as handle, warnings.catch_warnings():
        warnings.simplefilter("ignore")  # numpy warns of odd headers; the checks below say what is wrong
        try:
            version = fmt.read_magic(handle)
        except ValueError as error:
            raise SceneError(f"{source}: not a .npy file (bad magic bytes)") from error
        readers = {(1, 0): fmt.read_array_header_1_0, (2, 0): fmt.read_array_header_2_0}
        if version not in readers:
            raise SceneError(f"{source}: unsupported .npy format version {version[0]}.{version[1]}")
        try:
            shape, _fortran_order, dtype = readers[version](handle, max_header_size=NPY_MAX_HEADER_BYTES)
        except (ValueError, SyntaxError, tokenize.TokenError, MemoryError, RecursionError, OverflowError) as error:
            raise SceneError(f"{source}: corrupt .npy header ({error})") from error
        start = handle.tell()
    shape = tuple(int(n) for n in shape)
    if dtype.hasobject:
        raise SceneError(f"{source}: dtype object, expected float32 (object arrays need pickle, never loaded)")
    needed = start + math.prod(shape) * dtype.itemsize
    size = file.stat().st_size
    if size < needed:
        raise SceneError(f"{source}: truncated .npy file: the header declares shape {shape} "
                         f"({needed} bytes) but the file has {size} bytes")
    return dtype, shape, start


def read_npy(file: Path, source: str) -> np.ndarray:
    """The (N, 3|2, 3) array of a .npy scene file (validated later by the Scene)."""
    dtype, shape, _ = npy_header(file, source)
    check_layout(dtype, shape, source)
    MAX_PRIMITIVES.check(shape[0], source, "primitive count", SceneError)
    try:
        return np.load(file, allow_pickle=False)
    except (ValueError, EOFError) as error:
        raise SceneError(f"{source}: cannot read .npy file ({error})") from error


def is_frames_file(file: Path) -> bool:
    """Whether a .npy file's header declares four dimensions (an animation); False if unreadable."""
    try:
        with open(file, "rb") as handle, warnings.catch_warnings():
            warnings.simplefilter("ignore")
            version = np.lib.format.read_magic(handle)
            reader = {(1, 0): np.lib.format.read_array_header_1_0, (2, 0): np.lib.format.read_array_header_2_0}[version]
            shape = reader(handle, max_header_size=NPY_MAX_HEADER_BYTES)[0]
        return len(shape) == 4
    except Exception:  # only a probe: the reader names what is wrong
        return False


def read_frames(file: Path, source: str) -> np.ndarray:
    """The (F, N, 3|2, 3) frames of an animation file, memory-mapped (a frame is read when used)."""
    dtype, shape, start = npy_header(file, source)
    if len(shape) != 4 or shape[0] < 1:
        raise SceneError(f"{source}: shape {shape}, expected (F, N, 3, 3) or (F, N, 2, 3) frames")
    check_layout(dtype, shape[1:], source)
    MAX_PRIMITIVES.check(shape[0] * shape[1], source, "primitives of all frames", SceneError)
    try:
        return np.load(file, mmap_mode="r", allow_pickle=False)
    except (ValueError, EOFError, OSError) as error:
        raise SceneError(f"{source}: cannot read the animation ({error})") from error
