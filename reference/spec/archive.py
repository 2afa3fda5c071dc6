"""Zip archives of `.npy` arrays plus a `meta.json`: the container of trace and BVH files.

Readable without Python: any zip library and any `.npy` reader (the format is a short text header
and raw little-endian data) open it; the Rust debugger does. Writes go to a temporary file in the
destination folder and are renamed into place, so a failed write never leaves half a file.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import tempfile
import zipfile
from pathlib import Path

import numpy as np

from ploc.reference.spec.errors import TraceError


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike):
    """Yield a temporary path beside `path`; rename it into place only if the block succeeds."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as e:  # name the file the user asked for, not the temporary one
        raise OSError(e.errno, e.strerror, str(path)) from None
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; a written file gets the usual mode
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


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


def read_archive(path: str | os.PathLike, fmt: str, max_version: int) -> tuple[dict, dict[str, np.ndarray]]:
    """Read an archive of format `fmt`; every failure is a TraceError naming the file."""
    path = Path(path)
    if not path.is_file():
        raise TraceError(f"{path}: file not found")
    try:
        with zipfile.ZipFile(path) as z:
            meta = json.loads(z.read("meta.json"))
            if meta.get("format") != fmt:
                raise TraceError(f"{path}: not a {fmt} file (format is {meta.get('format')!r})")
            version = meta.get("version")
            if not isinstance(version, int) or version > max_version:
                raise TraceError(
                    f"{path}: {fmt} version {version} is newer than this PLOC Lab reads (up to {max_version}); upgrade ploc-lab"
                )
            arrays = {}
            for name, (dtype, shape) in meta["arrays"].items():
                with z.open(f"{name}.npy") as f:
                    a = np.lib.format.read_array(io.BytesIO(f.read()), allow_pickle=False)
                if a.dtype.str != dtype or list(a.shape) != shape:
                    raise TraceError(f"{path}: array {name} is {a.dtype.str}{list(a.shape)}, meta says {dtype}{shape}")
                arrays[name] = a
    except TraceError:
        raise
    except (zipfile.BadZipFile, KeyError, ValueError, OSError, EOFError, TypeError) as e:
        raise TraceError(f"{path}: truncated or corrupt {fmt} file ({type(e).__name__}: {e})") from None
    return meta, arrays
