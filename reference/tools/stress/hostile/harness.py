"""Checking a hostile file: the loader under a time budget, then `ploc build` on it, which must exit
2 for a bad file and leave neither its output nor a temporary file behind."""

from __future__ import annotations

import contextlib
import io
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from ploc.reference.tools.stress.hostile.table import HostileFile

LOAD_BUDGET_SECONDS = 5.0  # a hostile header must fail fast, never allocate or parse its claim

# ---------------------------------------------------------------------------------------------
# Checking a file: the loader, then the command line


@dataclass
class FileOutcome:
    name: str
    ok: bool
    message: str         # the SceneError's message, or what went wrong
    seconds: float
    output_left: bool    # did `ploc build --out` leave a file (or a temporary) behind?

    def to_json(self) -> dict:
        return dict(self.__dict__)


def write_case(case: HostileFile, folder: Path) -> Path:
    path = folder / case.name
    data = case.make()
    if data is None:
        path.mkdir(exist_ok=True)
    else:
        path.write_bytes(data)
    return path


def check_file(case: HostileFile, folder: Path | None = None, cli: Callable[[list[str]], int] | None = None) -> FileOutcome:
    """Load `case` and run `ploc build` on it through `cli` (the CLI's `main`, which the tools
    layer may not import itself); ok when both behave as the case expects."""
    with contextlib.ExitStack() as stack:
        if folder is None:
            folder = Path(stack.enter_context(tempfile.TemporaryDirectory(prefix="ploc-hostile-")))
        path = write_case(case, folder)
        ok, message, seconds = _load(path, case.expect)
        if cli is None:
            return FileOutcome(case.name, ok, message, seconds, False)
        code, left = _cli_build(path, folder, cli)
        expected_code = 0 if case.expect is None else 2
        if code != expected_code:
            ok, message = False, f"ploc build exited {code}, expected {expected_code}: {message}"
        if left != (case.expect is None):
            ok = False
            message = ("ploc build left output behind for a bad file" if left else "ploc build wrote no BVH") + f": {message}"
        return FileOutcome(case.name, ok, message, seconds, left and case.expect is not None)


def _load(path: Path, expect) -> tuple[bool, str, float]:
    from ploc.reference.spec.errors import SceneError
    from ploc.reference.tools.scenes import load_scene

    start = time.perf_counter()
    try:
        scene = load_scene(str(path))
    except SceneError as error:
        seconds = time.perf_counter() - start
        text = str(error)
        if expect is None:
            return False, f"a valid file was rejected: {text}", seconds
        missing = [word for word in (str(path), *expect) if word not in text]
        if missing:
            return False, f"the error lacks {missing}: {text}", seconds
        if seconds > LOAD_BUDGET_SECONDS:
            return False, f"took {seconds:.1f} s to reject: {text}", seconds
        return True, text, seconds
    except Exception as error:  # anything but a SceneError is a crash of the loader
        return False, f"crashed: {type(error).__name__}: {error}", time.perf_counter() - start
    seconds = time.perf_counter() - start
    if expect is not None:
        return False, f"loaded {len(scene)} primitives, expected an error with {list(expect)}", seconds
    return True, f"loaded {len(scene)} {scene.kind}", seconds


def _cli_build(path: Path, folder: Path, main: Callable[[list[str]], int]) -> tuple[int, bool]:
    """Exit code of `ploc build PATH --out OUT.bvh --json`, and whether any output is left."""
    out = folder / f"{path.name}.out.bvh"
    before = set(folder.iterdir())
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        try:
            code = main(["build", str(path), "--impl", "vectorized", "--out", str(out), "--json", "--no-metrics"])
        except SystemExit as exit_:
            code = exit_.code if isinstance(exit_.code, int) else 1
    created = set(folder.iterdir()) - before
    for leftover in created:
        leftover.unlink()
    return code, bool(created)


