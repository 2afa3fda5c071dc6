"""The file boundary: what this run reads must be a regular file, what it writes is atomic.

Reading: `regular_input` refuses FIFOs, devices and folders before any open; JSON is read with a
size and a nesting limit (limits.py).

Writing (`atomic_path`): an output is a regular file, never one of this run's inputs, never a
folder, a FIFO, a device or a link to one; the temporary file's name fits the folder's NAME_MAX
whenever the output's own name does; and the temporary file is removed on any exception,
including the ones the CLI raises for SIGINT, SIGTERM and SIGHUP (signals.py holds them off while
a temporary file is created and recorded).
"""

from __future__ import annotations

import contextlib
import json
import os
import stat
import tempfile
from pathlib import Path

from ploc.reference.spec.errors import PlocError, TraceError
from ploc.reference.io.limits import MAX_JSON_BYTES, MAX_NESTING_DEPTH, Limit
from ploc.reference.io.signals import signals_held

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
        with signals_held():
            fd, tmp = tempfile.mkstemp(prefix=prefix, suffix=suffix, dir=path.parent)
            _LIVE_TEMPORARIES.add(tmp)
    except OSError as e:  # name the file the user asked for, not the temporary one
        raise OSError(e.errno, e.strerror, str(path)) from None
    os.close(fd)
    try:
        yield Path(tmp)
        check_output_path(path, what)  # the block may have run long: nothing special appeared since
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; a written file gets the usual mode
        os.replace(tmp, path)
    except OSError as e:
        Path(tmp).unlink(missing_ok=True)
        # A failed write (a full disk, a file size limit) names the file the user asked for: the
        # writer saw the temporary name, or none at all (zipfile, a library writing a stream).
        if e.filename in (None, tmp, str(Path(tmp))):
            raise OSError(e.errno, e.strerror, str(path)) from None
        raise
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    finally:
        _LIVE_TEMPORARIES.discard(tmp)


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


