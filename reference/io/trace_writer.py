"""TraceWriter: write a PLOC trace from any Python implementation of PLOC (not only PLOC Lab's).

    from ploc.reference.io.trace_writer import TraceWriter

    with TraceWriter("mine.trace", primitives=n, execution="my-ploc",
                     config={"radius": 8, "ties": "paper"},
                     choices={"distance": "float64", "frame": "input", "morton": "own"}) as w:
        w.array("morton/codes", codes)          # any array of the format, in any order
        w.array("sort/order", order)
        for each iteration:
            w.iteration(nn=nn, clusters=clusters)   # the fields you record, the same every time
        w.array("nodes/lo", lo); ...
    # `ploc verify mine.trace SCENE` checks it; `ploc debug mine.trace` steps through it

Arrays are checked against the trace format's table (reference/spec/schema/trace.py: name,
dtype, shape) as they are written; each goes straight into the file (a stored zip member), and
the per-iteration arrays, whose lengths are known only at the end, are spooled to temporary
files, so no array is held twice. The file appears only when the block ends without an error
(a temporary file renamed into place). The choices are those of docs/trace-format.md.
"""

from __future__ import annotations

import json
import os
import tempfile
import zipfile
from pathlib import Path

import numpy as np

from ploc.reference.io.files import atomic_path
from ploc.reference.spec.errors import TraceError
from ploc.reference.spec.schema import trace as schema

ITERATION_FIELDS = tuple(a.field for a in schema.group("iterations") if a.name != "iterations/offsets")


class TraceWriter:
    def __init__(self, path: str | os.PathLike, primitives: int, execution: str = "foreign",
                 config: dict | None = None, choices: dict | None = None, created_by: str = "TraceWriter") -> None:
        if type(primitives) is not int or primitives < 1:
            raise TraceError(f"{path}: a trace needs a positive primitive count, got {primitives!r}")
        self.path, self.n = Path(path), primitives
        self.meta = {"format": schema.FORMAT, "version": schema.VERSION, "created_by": created_by,
                     "execution": execution, "primitives": primitives, "digest": "", "config": dict(config or {})}
        if choices:
            self.meta["choices"] = dict(choices)
        self._listing: dict[str, list] = {}
        self._offsets = [0]
        self._spools: dict[str, tuple] = {}
        self._bvh_nodes: int | None = None

    def __enter__(self) -> "TraceWriter":
        self._atomic = atomic_path(self.path, "trace file")
        tmp = self._atomic.__enter__()
        self._zip = zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_STORED, allowZip64=True)
        return self

    def __exit__(self, kind, value, tb) -> bool:
        try:
            if kind is None:
                self._finish()
            self._zip.close()
        finally:
            for _, handle in self._spools.values():
                handle.close()
            self._atomic.__exit__(kind, value, tb)
        return False

    def array(self, name: str, values) -> None:
        """Write one array of the format (its dtype and shape checked against the table)."""
        spec = schema.BY_NAME.get(name)
        if spec is None:
            raise TraceError(f"{self.path}: {name} is not an array of the trace format")
        if name.startswith("iterations/") and name != "iterations/offsets":
            raise TraceError(f"{self.path}: {name} is written per iteration, by iteration()")
        a = np.ascontiguousarray(values)
        if a.dtype.str != spec.dtype and np.can_cast(a.dtype, spec.dtype, "same_kind"):
            a = a.astype(spec.dtype)
        if name == "bvh/left":
            self._bvh_nodes = len(a)
        want = self._shape(spec, len(a) if name.startswith("bvh/") and spec.shape[0] == "B" else None)
        if a.dtype.str != spec.dtype or (want is not None and a.shape != want):
            raise TraceError(f"{self.path}: {name} is {a.dtype.str}{list(a.shape)}, the format needs {spec.dtype}"
                             f"{list(want) if want is not None else list(spec.shape)}")
        self._member(name, a.dtype, a.shape, [a])

    def iteration(self, **fields) -> None:
        """One PLOC iteration: any of clusters, nn, distance, new_node, next_position (slot order)."""
        unknown = set(fields) - set(ITERATION_FIELDS)
        if unknown:
            raise TraceError(f"{self.path}: iteration() knows {', '.join(ITERATION_FIELDS)}, not {', '.join(sorted(unknown))}")
        given = {f: v for f, v in fields.items() if v is not None}
        if not self._spools and len(self._offsets) == 1:
            for f in given:
                self._spools[f] = (schema.BY_NAME[f"iterations/{f}"].dtype, tempfile.TemporaryFile())
        if set(given) != set(self._spools):
            raise TraceError(f"{self.path}: every iteration records the same fields ({', '.join(self._spools) or 'none'})")
        counts = {len(np.asarray(v)) for v in given.values()}
        if len(counts) > 1:
            raise TraceError(f"{self.path}: iteration {len(self._offsets) - 1}'s fields differ in length")
        count = counts.pop() if counts else int(fields.get("count", 0))
        for f, v in given.items():
            dtype, handle = self._spools[f]
            handle.write(np.ascontiguousarray(v, dtype=dtype).tobytes())
        self._offsets.append(self._offsets[-1] + count)

    def _shape(self, spec, b=None):
        s = self._offsets[-1]
        k = len(self._offsets) - 1
        if "S" in spec.shape or "K+1" in spec.shape:
            return None  # known only at the end
        return schema.shape(spec, self.n, k, s, b)

    def _member(self, name: str, dtype: np.dtype, shape: tuple, chunks) -> None:
        if name in self._listing:
            raise TraceError(f"{self.path}: {name} is written twice")
        header = _npy_header(np.dtype(dtype), shape)
        nbytes = len(header) + int(np.prod(shape, dtype=np.int64)) * np.dtype(dtype).itemsize
        with self._zip.open(f"{name}.npy", "w", force_zip64=nbytes >= 1 << 31) as out:
            out.write(header)
            for chunk in chunks:
                out.write(chunk.tobytes() if isinstance(chunk, np.ndarray) else chunk)
        self._listing[name] = [np.dtype(dtype).str, [int(d) for d in shape]]

    def _finish(self) -> None:
        s = self._offsets[-1]
        for f, (dtype, handle) in self._spools.items():
            handle.seek(0)
            self._member(f"iterations/{f}", np.dtype(dtype), (s,), iter(lambda h=handle: h.read(1 << 20), b""))
        self._member("iterations/offsets", np.dtype("<i8"), (len(self._offsets),), [np.asarray(self._offsets, "<i8")])
        self.meta["iterations"] = len(self._offsets) - 1
        self.meta["arrays"] = self._listing
        self._zip.writestr("meta.json", json.dumps(self.meta, indent=1, sort_keys=True))


def _npy_header(dtype: np.dtype, shape: tuple) -> bytes:
    import io

    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, {"descr": dtype.str, "fortran_order": False, "shape": tuple(shape)})
    return buf.getvalue()
