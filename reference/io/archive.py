"""Zip archives of `.npy` arrays plus a `meta.json`: the container of traces and BVH files.

Readable without Python: any zip library and any `.npy` reader (the format is a short text header
and raw little-endian data) open it; the Rust debugger does. Writes go through the file boundary
(files.atomic_path): a temporary file in the destination folder renamed into place, so a failed or
interrupted write never leaves half a file (docs/limits.md).

An archive is read strictly: meta.json is a JSON object whose `arrays` declares every member's
dtype (little-endian numbers only) and shape; the members are exactly meta.json and the declared
`NAME.npy`, each stored or deflated, never encrypted; each `.npy` header must agree with meta.json;
and each member is inflated into an array of its declared size, reading no byte more, so a lying
size or a zip bomb is refused without the memory it claims. Every failure is one TraceError naming
the file (and the member).
"""

from __future__ import annotations

import io
import json
import math
import os
import struct
import zipfile
import zlib
from pathlib import Path

import numpy as np

from ploc.reference.spec.errors import TraceError
from ploc.reference.io.files import atomic_path, json_kind, parse_json, regular_input
from ploc.reference.io.limits import (MAX_ARCHIVE_MEMBERS, MAX_INFLATED_BYTES, MAX_META_BYTES, MAX_RATIO,
                                      NPY_MAX_HEADER_BYTES, RATIO_FLOOR)

# The dtypes an archive may hold: little-endian numbers a reader without numpy can decode.
ARCHIVE_DTYPES = ("|u1", "|i1", "|b1", "<u2", "<i2", "<u4", "<i4", "<u8", "<i8", "<f4", "<f8")
ARCHIVE_COMPRESSION = (zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED)
_CHUNK = 1 << 20


def write_archive(path: str | os.PathLike, meta: dict, arrays: dict[str, np.ndarray], compress: bool = True) -> Path:
    meta = dict(meta, arrays={name: [a.dtype.str, list(a.shape)] for name, a in arrays.items()})
    compression = zipfile.ZIP_DEFLATED if compress else zipfile.ZIP_STORED
    with atomic_path(path) as tmp, open(tmp, "wb") as handle:
        z = zipfile.ZipFile(handle, "w", compression=compression, compresslevel=1)
        try:
            z.writestr("meta.json", json.dumps(meta, indent=1, sort_keys=True))
            for name, a in arrays.items():
                buf = io.BytesIO()
                np.lib.format.write_array(buf, np.ascontiguousarray(a), allow_pickle=False)
                z.writestr(f"{name}.npy", buf.getvalue())
        except BaseException:
            # A signal inside zipfile's own bookkeeping (between marking a member open and handing
            # out its writer) leaves it believing a member is open, so closing it raises, now and
            # again in its finaliser at exit. The temporary file goes anyway: drop the zip unclosed.
            z.fp = None
            raise
        z.close()
    return Path(path)


# ---------------------------------------------------------------------------------------------
# Reading


def _member_count(handle, source: str) -> int:
    """Entries the end-of-central-directory record declares, read before zipfile parses them."""
    end = zipfile._EndRecData(handle)  # zipfile's own parser of the end record (zip64 included)
    if not end:
        raise TraceError(f"{source}: not a zip archive (no end-of-central-directory record)")
    return int(end[zipfile._ECD_ENTRIES_TOTAL])


def _declared_arrays(meta: dict, source: str) -> dict[str, tuple[np.dtype, tuple[int, ...], int]]:
    """meta['arrays'] checked: {name: (dtype, shape, bytes)}; sizes summed against the limit."""
    listed = meta.get("arrays")
    if not isinstance(listed, dict):
        raise TraceError(f"{source}: meta.json 'arrays' is not an object")
    MAX_ARCHIVE_MEMBERS.check(len(listed) + 1, source, "member count")
    out, total = {}, 0
    for name, spec in listed.items():
        if not (isinstance(spec, list) and len(spec) == 2 and isinstance(spec[0], str) and isinstance(spec[1], list)):
            raise TraceError(f"{source}: meta.json entry for array {name!r} is not [dtype, shape]")
        dtype, shape = spec
        if dtype not in ARCHIVE_DTYPES:
            raise TraceError(f"{source}: array {name} has dtype {dtype!r}; an archive holds only {', '.join(ARCHIVE_DTYPES)}")
        if not all(type(d) is int and d >= 0 for d in shape) or len(shape) > 8:
            raise TraceError(f"{source}: array {name} has a bad shape {shape!r} (at most 8 non-negative integers)")
        nbytes = math.prod(shape) * np.dtype(dtype).itemsize
        total += nbytes
        MAX_INFLATED_BYTES.check(total, source, "declared array bytes")
        out[name] = (np.dtype(dtype), tuple(shape), nbytes)
    return out


def _read_member_bytes(z: zipfile.ZipFile, info: zipfile.ZipInfo, limit: int, source: str) -> bytes:
    """A member's bytes, inflating at most `limit` + 1 of them whatever its header claims."""
    with z.open(info) as f:
        data = f.read(limit + 1)
        if len(data) > limit:
            raise TraceError(f"{source}: member {info.filename} inflates past the limit of {limit} bytes "
                             f"(set ${MAX_META_BYTES.name} to allow more)")
        f.read(1)  # reach the end, so zipfile checks the CRC
    return data


def _read_npy_member(z: zipfile.ZipFile, info: zipfile.ZipInfo, name: str,
                     dtype: np.dtype, shape: tuple[int, ...], nbytes: int, source: str) -> np.ndarray:
    """Inflate one `.npy` member straight into an array of its declared size, no byte more."""
    member = f"{source}: member {info.filename}"
    with z.open(info) as f:
        try:
            version = np.lib.format.read_magic(f)
            readers = {(1, 0): np.lib.format.read_array_header_1_0, (2, 0): np.lib.format.read_array_header_2_0}
            if version not in readers:
                raise ValueError(f"unsupported .npy version {version}")
            got_shape, fortran, got_dtype = readers[version](f, max_header_size=NPY_MAX_HEADER_BYTES)
        except (ValueError, SyntaxError) as e:
            raise TraceError(f"{member}: bad .npy header ({e})") from None
        if got_dtype.str != dtype.str or tuple(got_shape) != shape or fortran:
            order = ", Fortran order" if fortran else ""
            raise TraceError(f"{member}: the .npy header says {got_dtype.str}{list(got_shape)}{order}, "
                             f"meta.json says {dtype.str}{list(shape)}")
        array = np.empty(shape, dtype=dtype)
        view = memoryview(array.reshape(-1).view(np.uint8)) if nbytes else memoryview(b"")
        done = 0
        while done < nbytes:
            got = f.readinto(view[done:done + _CHUNK])
            if not got:
                raise TraceError(f"{member}: truncated: {done} of the {nbytes} data bytes its header declares")
            done += got
        if f.read(1):  # also reaches the end, so zipfile checks the CRC
            raise TraceError(f"{member}: longer than its header declares ({dtype.str}{list(shape)})")
    return array


def _check_ratio(info: zipfile.ZipInfo, source: str) -> None:
    """A member over RATIO_FLOOR bytes may claim at most MAX_RATIO times its compressed size: deflate
    never passes about 1032 to 1, so more is a forged size, refused before its memory is set aside."""
    if info.file_size > RATIO_FLOOR:
        ratio = info.file_size // max(info.compress_size, 1)
        MAX_RATIO.check(ratio, source, f"member {info.filename}: compression ratio")


def read_archive(path: str | os.PathLike, fmt: str, max_version: int) -> tuple[dict, dict[str, np.ndarray]]:
    """Read an archive of format `fmt` through the boundary; every failure is a TraceError naming the file."""
    path = regular_input(path, TraceError, f"{fmt} file")
    source = os.fspath(path)
    try:
        with open(path, "rb") as handle:
            MAX_ARCHIVE_MEMBERS.check(_member_count(handle, source), source, "member count")
            with zipfile.ZipFile(handle) as z:
                return _read_open_archive(z, source, fmt, max_version)
    except TraceError:
        raise
    except (zipfile.BadZipFile, zlib.error, EOFError, OSError, NotImplementedError, RuntimeError,
            ValueError, KeyError, struct.error) as e:
        raise TraceError(f"{source}: truncated or corrupt {fmt} file ({type(e).__name__}: {e})") from None


def _read_open_archive(z: zipfile.ZipFile, source: str, fmt: str, max_version: int):
    infos = z.infolist()
    MAX_ARCHIVE_MEMBERS.check(len(infos), source, "member count")
    by_name: dict[str, zipfile.ZipInfo] = {}
    for info in infos:
        if info.filename in by_name:
            raise TraceError(f"{source}: member {info.filename} appears twice")
        if info.compress_type not in ARCHIVE_COMPRESSION:
            raise TraceError(f"{source}: member {info.filename} uses zip compression method {info.compress_type}; "
                             f"only stored (0) and deflated (8) are read")
        if info.flag_bits & 0x1:
            raise TraceError(f"{source}: member {info.filename} is encrypted")
        by_name[info.filename] = info
    if "meta.json" not in by_name:
        raise TraceError(f"{source}: not a {fmt} file (no meta.json member)")
    meta_info = by_name["meta.json"]
    meta_limit = MAX_META_BYTES.value
    MAX_META_BYTES.check(meta_info.file_size, source, "meta.json size")
    _check_ratio(meta_info, source)
    meta = parse_json(_read_member_bytes(z, meta_info, meta_limit, source), f"{source}: meta.json")
    if not isinstance(meta, dict):
        raise TraceError(f"{source}: meta.json is {json_kind(meta)}, not an object")
    if meta.get("format") != fmt:
        raise TraceError(f"{source}: not a {fmt} file (format is {meta.get('format')!r})")
    version = meta.get("version")
    if type(version) is not int or version < 1:
        raise TraceError(f"{source}: {fmt} version {version!r} is not a positive integer")
    if version > max_version:
        raise TraceError(f"{source}: {fmt} version {version} is newer than this PLOC Lab reads "
                         f"(up to {max_version}); upgrade ploc-lab")
    declared = _declared_arrays(meta, source)
    expected = {"meta.json", *(f"{name}.npy" for name in declared)}
    extra = sorted(set(by_name) - expected)
    if extra:
        raise TraceError(f"{source}: member {extra[0]} is not declared in meta.json")
    missing = sorted(expected - set(by_name))
    if missing:
        raise TraceError(f"{source}: member {missing[0]} declared in meta.json is missing")
    arrays = {}
    for name, (dtype, shape, nbytes) in declared.items():
        info = by_name[f"{name}.npy"]
        # A .npy header is at most NPY_MAX_HEADER_BYTES: a member claiming more is a lie, seen before inflating.
        if info.file_size > nbytes + NPY_MAX_HEADER_BYTES + 16 or info.file_size < nbytes:
            raise TraceError(f"{source}: member {info.filename} claims {info.file_size} bytes for "
                             f"{dtype.str}{list(shape)} ({nbytes} data bytes)")
        _check_ratio(info, source)
        arrays[name] = _read_npy_member(z, info, name, dtype, shape, nbytes, source)
    return meta, arrays
