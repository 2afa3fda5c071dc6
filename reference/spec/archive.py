"""Zip archives of `.npy` arrays plus a `meta.json`, and the reading and writing boundaries.

Readable without Python: any zip library and any `.npy` reader (the format is a short text header
and raw little-endian data) open it; the Rust debugger does, and mirrors the limits below by name.
Writes go to a temporary file in the destination folder and are renamed into place, so a failed or
interrupted write never leaves half a file (docs/limits.md).

The reading boundary. Every file the CLI reads passes one of these readers, which check a declared
limit BEFORE allocating anything the file claims, and name the limit (its environment variable) in
the error, so a user who needs more knows what to set:

    PLOC_MAX_PRIMITIVES        primitives in one scene (all frames of an animation together)
    PLOC_MAX_ARCHIVE_MEMBERS   members of a .trace / .bvh zip (counted from the end record, before
                               zipfile parses its directory)
    PLOC_MAX_INFLATED_BYTES    bytes all members of one archive inflate to, enforced while inflating
    PLOC_MAX_META_BYTES        bytes of an archive's meta.json
    PLOC_MAX_JSON_BYTES        bytes of any other JSON document (bench JSON, glTF JSON)
    PLOC_MAX_NESTING_DEPTH     nesting of JSON values and of glTF node hierarchies
    PLOC_MAX_HEADER_BYTES      bytes of a text header (.npy header, PLY header)
    PLOC_MAX_FRAMES            frames of an animation (--frames, folders and (F, N, 3, 3) files)
    PLOC_MAX_PAPER_TIES        identical primitives built with --ties paper (one merge per iteration:
                               time and trace size grow as the square of this count)
    PLOC_MAX_SOURCE_BYTES      bytes of a Python source a lesson check reads

An archive is read strictly: meta.json is a JSON object whose `arrays` declares every member's
dtype (little-endian numbers only) and shape; the members are exactly meta.json and the declared
`NAME.npy`, each stored or deflated, never encrypted; each `.npy` header must agree with meta.json;
and each member is inflated into an array of its declared size, reading no byte more, so a lying
size or a zip bomb is refused without the memory it claims. Every failure is one TraceError naming
the file (and the member).

The writing boundary (`atomic_path`): an output is a regular file, never one of this run's inputs,
never a folder, a FIFO, a device or a link to one; the temporary file's name fits the folder's
NAME_MAX whenever the output's own name does; and the temporary file is removed on any exception,
including the ones the CLI raises for SIGINT, SIGTERM and SIGHUP.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import signal
import stat
import struct
import tempfile
import zipfile
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ploc.reference.spec.errors import PlocError, TraceError

# ---------------------------------------------------------------------------------------------
# Limits


@dataclass(frozen=True)
class Limit:
    """A declared limit: a default, overridable by the environment variable `name`."""

    name: str
    default: int
    unit: str

    @property
    def value(self) -> int:
        """The limit in force: $NAME if set (a positive integer, e.g. 2e9 or 4_000_000), else the default."""
        text = os.environ.get(self.name, "").strip()
        if not text:
            return self.default
        try:
            value = int(float(text)) if any(c in text for c in ".eE") else int(text)
        except (ValueError, OverflowError):
            raise PlocError(f"${self.name}={text!r} is not a positive integer") from None
        if value < 1:
            raise PlocError(f"${self.name}={text!r} is not a positive integer")
        return value

    def check(self, amount: int, source: str, what: str, error: type[PlocError] = TraceError) -> None:
        """Raise `error` naming `source`, the amount and this limit when `amount` exceeds it."""
        limit = self.value
        if amount > limit:
            raise error(f"{source}: {what} {amount} exceeds the limit of {limit} {self.unit} "
                        f"(set ${self.name} to allow more)")


# Why these defaults: the largest scene the project builds is 12.6 million triangles (builtin:city,
# n=1024) and the scale benchmark tiles 10 million; 50 million float32 triangles are 1.8 GB, the
# most a lab machine with 16 GB should be asked to hold with its tree and trace.
MAX_PRIMITIVES = Limit("PLOC_MAX_PRIMITIVES", 50_000_000, "primitives")
# A trace holds 33 members (32 arrays and meta.json); four times that leaves room for new arrays.
MAX_ARCHIVE_MEMBERS = Limit("PLOC_MAX_ARCHIVE_MEMBERS", 128, "members")
# A 10-million-primitive trace inflates to about 3.5 GB; 8 GiB is twice that.
MAX_INFLATED_BYTES = Limit("PLOC_MAX_INFLATED_BYTES", 8 << 30, "bytes")
# meta.json holds a config and a list of arrays, a few kilobytes.
MAX_META_BYTES = Limit("PLOC_MAX_META_BYTES", 1 << 20, "bytes")
# A full bench.json is a few megabytes; a glTF's JSON rarely passes tens of megabytes.
MAX_JSON_BYTES = Limit("PLOC_MAX_JSON_BYTES", 256 << 20, "bytes")
# Our JSON nests 6 deep; glTF scenes exported from DCC tools nest nodes a few dozen deep. trimesh
# flattens a node chain in super-quadratic time (3000 nodes: over a minute); 256 took 16 ms.
MAX_NESTING_DEPTH = Limit("PLOC_MAX_NESTING_DEPTH", 256, "levels")
# numpy's own cap on a .npy header is 10000 bytes; real PLY headers are under a kilobyte.
MAX_HEADER_BYTES = Limit("PLOC_MAX_HEADER_BYTES", 1 << 20, "bytes")
NPY_MAX_HEADER_BYTES = 10_000  # numpy's read_array_header default; headers this writes are 128
# Each frame keeps its tree: a frame of the default city (3080 triangles) holds 260 kB, so a
# thousand frames are 260 MB, and 40 seconds of animation at 25 frames per second.
MAX_FRAMES = Limit("PLOC_MAX_FRAMES", 1_000, "frames")
# --ties paper merges one pair per iteration on identical primitives: n copies cost about n^2 / 2
# cluster visits. Measured (2-core lab machine, native): 8192 copies build in 1.6 s, but their
# trace takes 22 s, 1.5 GB of memory and 137 MB on disk; 4096 copies take a quarter of that.
MAX_PAPER_TIES = Limit("PLOC_MAX_PAPER_TIES", 4096, "identical primitives")
# A learner's exercise file is a page or two of Python.
MAX_SOURCE_BYTES = Limit("PLOC_MAX_SOURCE_BYTES", 1 << 20, "bytes")

LIMITS = (MAX_PRIMITIVES, MAX_ARCHIVE_MEMBERS, MAX_INFLATED_BYTES, MAX_META_BYTES, MAX_JSON_BYTES,
          MAX_NESTING_DEPTH, MAX_HEADER_BYTES, MAX_FRAMES, MAX_PAPER_TIES, MAX_SOURCE_BYTES)

# The dtypes an archive may hold: little-endian numbers a reader without numpy can decode.
ARCHIVE_DTYPES = ("|u1", "|i1", "|b1", "<u2", "<i2", "<u4", "<i4", "<u8", "<i8", "<f4", "<f8")
ARCHIVE_COMPRESSION = (zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED)
_CHUNK = 1 << 20


# ---------------------------------------------------------------------------------------------
# Inputs of this run: the writing boundary refuses to replace any of them


_INPUTS: set[tuple[int, int]] = set()
_GUARDING = [False]


def note_input(path: str | os.PathLike) -> None:
    """Remember that this command reads `path`, so no output of it may replace it (inside `guarding_inputs`)."""
    if not _GUARDING[0]:
        return
    with contextlib.suppress(OSError):
        st = os.stat(path)
        _INPUTS.add((st.st_dev, st.st_ino))


@contextlib.contextmanager
def guarding_inputs():
    """One command (the CLI wraps each in this): the files it reads may not be replaced by what it
    writes. Outside, a library user may read a file and write it back on purpose."""
    _INPUTS.clear()
    _GUARDING[0] = True
    try:
        yield
    finally:
        _GUARDING[0] = False
        _INPUTS.clear()


def regular_input(path: str | os.PathLike, error: type[PlocError] = TraceError, what: str = "file") -> Path:
    """`path` as a Path when it is a regular file (or a link to one) that this process may open.

    A FIFO or a device would block or stream forever, so they are refused before any open.
    """
    if os.fspath(path) == "":  # before Path(), which makes "" the current folder
        raise error(f"'': empty {what} name")
    path = Path(path)
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise error(f"{path}: file not found") from None
    except OSError as e:
        raise error(f"{path}: cannot read {what} ({e.strerror or e})") from None
    if stat.S_ISDIR(st.st_mode):
        raise error(f"{path}: is a directory, not a {what}")
    if not stat.S_ISREG(st.st_mode):
        raise error(f"{path}: not a regular file (a FIFO, socket or device is never read)")
    note_input(path)
    return path


# ---------------------------------------------------------------------------------------------
# JSON


def json_depth(value) -> int:
    """Nesting depth of a parsed JSON value (a scalar is 0), without recursion."""
    depth, stack = 0, [(value, 1)]
    while stack:
        item, level = stack.pop()
        if isinstance(item, dict):
            children = item.values()
        elif isinstance(item, list):
            children = item
        else:
            continue
        depth = max(depth, level)
        stack.extend((child, level + 1) for child in children)
    return depth


def json_kind(value) -> str:
    """'a list', 'null', 'a string'...: a parsed JSON value's kind in JSON's words, for messages."""
    if value is None:
        return "null"
    kinds = ((bool, "a boolean"), (dict, "an object"), (list, "a list"), (str, "a string"), ((int, float), "a number"))
    return next(name for kind, name in kinds if isinstance(value, kind))


def parse_json(data: bytes, source: str, error: type[PlocError] = TraceError):
    """Parse JSON bytes (UTF-8, a BOM allowed) and check MAX_NESTING_DEPTH."""
    limit = MAX_NESTING_DEPTH.value
    try:
        text = data.decode("utf-8-sig")
        value = json.loads(text)
    except RecursionError:
        raise error(f"{source}: JSON nesting depth exceeds the limit of {limit} levels "
                    f"(set ${MAX_NESTING_DEPTH.name} to allow more)") from None
    except UnicodeDecodeError as e:
        raise error(f"{source}: JSON is not UTF-8 (byte {e.start})") from None
    except ValueError as e:  # json.JSONDecodeError, and ints longer than Python's digit limit
        raise error(f"{source}: not valid JSON ({e})") from None
    MAX_NESTING_DEPTH.check(json_depth(value), source, "JSON nesting depth", error)
    return value


def read_json(path: str | os.PathLike, error: type[PlocError] = TraceError, limit: Limit = MAX_JSON_BYTES):
    """Read a JSON file through the boundary: a regular file, at most `limit` bytes, bounded nesting."""
    path = regular_input(path, error, "JSON file")
    source = os.fspath(path)
    limit.check(path.stat().st_size, source, "JSON file size", error)
    try:
        data = path.read_bytes()
    except OSError as e:
        raise error(f"{source}: cannot read file ({e.strerror or e})") from None
    return parse_json(data, source, error)


# ---------------------------------------------------------------------------------------------
# Writing


_LIVE_TEMPORARIES: set[str] = set()


def check_output_path(path: str | os.PathLike, what: str = "output file") -> Path:
    """Refuse an output path that is empty, a folder, a special file (or a link to one) or an input."""
    text = os.fspath(path)
    if text == "":
        raise PlocError(f"'': empty {what} name")
    path = Path(text)
    if text.endswith(os.sep):
        raise PlocError(f"{path}: {what} names a folder; give a file name")
    try:
        st = os.stat(path)  # follows links: a link to /dev/null is /dev/null
    except FileNotFoundError:
        return path
    except OSError as e:
        raise PlocError(f"{path}: cannot write {what} ({e.strerror or e})") from None
    if stat.S_ISDIR(st.st_mode):
        raise PlocError(f"{path}: is a directory; the {what} must be a file name")
    if not stat.S_ISREG(st.st_mode):
        raise PlocError(f"{path}: not a regular file (a FIFO, device or socket is never written or replaced)")
    if (st.st_dev, st.st_ino) in _INPUTS:
        raise PlocError(f"{path}: is an input of this command; refusing to overwrite it")
    return path


def _temporary_affixes(name: str, folder: Path) -> tuple[str, str]:
    """mkstemp's (prefix, suffix): `.XXXXXXXX.NAME.tmp`-like names that keep NAME's suffix (matplotlib
    and others pick a format from it) and stay within the folder's NAME_MAX."""
    try:
        name_max = os.pathconf(folder, "PC_NAME_MAX")
    except (OSError, ValueError):
        name_max = 255
    extra = len(".") + 8 + len(".")  # the dot, mkstemp's 8 random characters, a separator
    raw = os.fsencode(name)
    room = max(name_max - extra, 1)
    if len(raw) > room:
        suffix = os.fsencode(Path(name).suffix)[: room // 2]
        raw = raw[: room - len(suffix)] + suffix
    return ".", "." + os.fsdecode(raw)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, what: str = "output file"):
    """Yield a temporary path beside `path`; rename it into place only if the block succeeds."""
    path = check_output_path(path, what)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        prefix, suffix = _temporary_affixes(path.name, path.parent)
        # A signal between creating the file and recording it would leave it behind: hold them off.
        with _signals_held():
            fd, tmp = tempfile.mkstemp(prefix=prefix, suffix=suffix, dir=path.parent)
            _LIVE_TEMPORARIES.add(tmp)
    except OSError as e:  # name the file the user asked for, not the temporary one
        raise OSError(e.errno, e.strerror, str(path)) from None
    os.close(fd)
    try:
        yield Path(tmp)
        check_output_path(path, what)  # the block may have run long: nothing special appeared since
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; a written file gets the usual mode
        try:
            os.replace(tmp, path)
        except OSError as e:
            raise OSError(e.errno, e.strerror, str(path)) from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    finally:
        _LIVE_TEMPORARIES.discard(tmp)


@contextlib.contextmanager
def _signals_held():
    """Block SIGINT, SIGTERM and SIGHUP for the block (where the platform can); they arrive after it."""
    held = [getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, name)]
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, held)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


def remove_temporaries() -> None:
    """Remove every temporary file still open (a last resort for a signal that skips the unwinding)."""
    for tmp in list(_LIVE_TEMPORARIES):
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        _LIVE_TEMPORARIES.discard(tmp)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_archive(path: str | os.PathLike, meta: dict, arrays: dict[str, np.ndarray], compress: bool = True) -> Path:
    meta = dict(meta, arrays={name: [a.dtype.str, list(a.shape)] for name, a in arrays.items()})
    compression = zipfile.ZIP_DEFLATED if compress else zipfile.ZIP_STORED
    with atomic_path(path) as tmp, zipfile.ZipFile(tmp, "w", compression=compression, compresslevel=1) as z:
        z.writestr("meta.json", json.dumps(meta, indent=1, sort_keys=True))
        for name, a in arrays.items():
            buf = io.BytesIO()
            np.lib.format.write_array(buf, np.ascontiguousarray(a), allow_pickle=False)
            z.writestr(f"{name}.npy", buf.getvalue())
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
        arrays[name] = _read_npy_member(z, info, name, dtype, shape, nbytes, source)
    return meta, arrays
