"""The harness of the hostile-input suite: run one `ploc` command on generated input and measure it.

`run_cli` runs `ploc.reference.cli.main.main(argv)` in this process (no interpreter start per
case), capturing stdout and stderr, timing it, and measuring the peak of Python and numpy memory
with tracemalloc (numpy reports its array buffers to tracemalloc). `Case` says what one hostile
input must give: the exit code, words of the first line of stderr, and bounds on memory and time;
`check` asserts them all, plus that an error is exactly one line (no traceback) and that the
command left nothing in its folder but the files the case expects.

The makers write small valid files (a trace, a BVH) once per session and the cases edit them:
`rewrite_archive` rebuilds a zip with chosen members, meta and arrays, so every way an archive
can lie is generated here, never committed.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import time
import tracemalloc
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

MB = 1 << 20


@dataclass
class Outcome:
    code: int
    stdout: str
    stderr: str
    seconds: float
    peak_bytes: int
    created: list[str]

    @property
    def first_line(self) -> str:
        lines = self.stderr.strip().splitlines()
        return lines[0] if lines else ""


def _tree(folder: Path) -> set[str]:
    return {str(p.relative_to(folder)) for p in folder.rglob("*")}


@contextlib.contextmanager
def environment(env: dict[str, str]):
    saved = {k: os.environ.get(k) for k in env}
    os.environ.update(env)
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def run_cli(argv: list[str], folder: Path, env: dict[str, str] | None = None) -> Outcome:
    from ploc.reference.cli.main import main

    before = _tree(folder)
    out, err = io.StringIO(), io.StringIO()
    tracemalloc.start()
    start = time.perf_counter()
    try:
        with environment(env or {}), contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = main(argv)
            except SystemExit as e:  # argparse's usage errors
                code = e.code if isinstance(e.code, int) else 2
    finally:
        seconds = time.perf_counter() - start
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
    return Outcome(code, out.getvalue(), err.getvalue(), seconds, peak, sorted(_tree(folder) - before))


@dataclass(frozen=True)
class Case:
    """One hostile input: `setup(folder)` writes it and returns the argv; the rest is what must happen."""

    id: str
    reader: str                                  # which reader or boundary it attacks (for the counts)
    setup: Callable[[Path], list[str]]
    code: int = 2
    words: tuple[str, ...] = ()                  # all must be in stderr's first line
    max_mb: float = 64.0
    max_seconds: float = 10.0
    outputs: tuple[str, ...] = ()                # files the command may leave (a success's output)
    env: dict = field(default_factory=dict)
    argparse: bool = False                       # an argparse usage error (one line too, pointing at --help)


def check(case: Case, folder: Path) -> Outcome:
    argv = case.setup(folder)
    outcome = run_cli(argv, folder, case.env)
    where = f"{case.id}: ploc {' '.join(argv)}\nstderr: {outcome.stderr[-2000:]}"
    assert outcome.code == case.code, f"exit {outcome.code}, expected {case.code}; {where}"
    if case.code == 2:
        lines = outcome.stderr.strip().splitlines()
        assert lines, f"no message; {where}"
        assert len(lines) == 1, f"an error must be one line, got {len(lines)}; {where}"
        assert lines[0].startswith("ploc: error: "), where
        assert "Traceback" not in outcome.stderr and "internal error" not in outcome.stderr, where
        if case.argparse:
            assert "--help" in lines[0], where
        text = lines[0]
        missing = [w for w in case.words if w not in text]
        assert not missing, f"the first line lacks {missing}; {where}"
    else:
        for w in case.words:
            assert w in outcome.stdout + outcome.stderr, f"{w!r} not in the output; {where}"
    assert outcome.peak_bytes <= case.max_mb * MB, f"peak memory {outcome.peak_bytes / MB:.1f} MB > {case.max_mb} MB; {where}"
    assert outcome.seconds <= case.max_seconds, f"took {outcome.seconds:.1f} s > {case.max_seconds} s; {where}"
    left = [p for p in outcome.created if p not in case.outputs]
    assert not left, f"left behind {left}; {where}"
    return outcome


# ---------------------------------------------------------------------------------------------
# Archives


def read_members(path: Path) -> dict[str, bytes]:
    with zipfile.ZipFile(path) as z:
        return {info.filename: z.read(info) for info in z.infolist()}


def npy(array: np.ndarray) -> bytes:
    buffer = io.BytesIO()
    np.lib.format.write_array(buffer, array, allow_pickle=False)
    return buffer.getvalue()


def rewrite_archive(source: Path, target: Path, *, meta: Callable[[dict], object] | None = None,
                    arrays: dict[str, np.ndarray | None] | None = None, members: dict[str, bytes | None] | None = None,
                    relist: bool = True, compression: int = zipfile.ZIP_DEFLATED) -> Path:
    """Copy archive `source` to `target` with edits: `arrays` replaces (or with None drops) arrays,
    `relist` updates meta's listing to match them, `meta` edits (or replaces) meta.json's object,
    `members` replaces (or drops) raw members last."""
    old = read_members(source)
    document = json.loads(old["meta.json"])
    content = {name: data for name, data in old.items() if name != "meta.json"}
    for name, array in (arrays or {}).items():
        content.pop(f"{name}.npy", None)
        document["arrays"].pop(name, None) if relist else None
        if array is not None:
            content[f"{name}.npy"] = npy(array)
            if relist:
                document["arrays"][name] = [array.dtype.str, list(array.shape)]
    if meta is not None:
        edited = meta(document)
        document = document if edited is None else edited
    raw = {"meta.json": json.dumps(document).encode() if not isinstance(document, bytes) else document, **content}
    for name, data in (members or {}).items():
        if data is None:
            raw.pop(name, None)
        else:
            raw[name] = data
    with zipfile.ZipFile(target, "w", compression=compression) as z:
        for name, data in raw.items():
            z.writestr(name, data)
    return target


def patch_sizes(path: Path, member: str, file_size: int) -> None:
    """Make the zip's local and central headers of `member` claim `file_size` inflated bytes (a lie)."""
    data = bytearray(path.read_bytes())
    name = member.encode()
    for signature, offset in ((b"PK\x03\x04", 22), (b"PK\x01\x02", 24)):
        start = 0
        while (i := data.find(signature, start)) >= 0:
            name_len_at = i + (26 if signature == b"PK\x03\x04" else 28)
            name_len = int.from_bytes(data[name_len_at:name_len_at + 2], "little")
            header = 30 if signature == b"PK\x03\x04" else 46
            if bytes(data[i + header:i + header + name_len]) == name:
                data[i + offset:i + offset + 4] = file_size.to_bytes(4, "little")
            start = i + 4
    path.write_bytes(bytes(data))
