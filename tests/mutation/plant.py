"""A pytest plugin that plants one bug (PLOC_MUTANT=name) in memory before ploc is imported.

Loaded with `-p tests.mutation.plant` by tests/mutation/run.py. A meta-path finder placed ahead
of the editable install's serves the mutated source of each edited module, so every module that
imports it sees the bug; nothing is written to disk. The failing test ids are written as JSON to
$PLOC_MUTANT_REPORT, with any edit whose text was not found ("stale").
"""

from __future__ import annotations

import importlib.abc
import importlib.util
import json
import os
import sys

from tests.mutation.mutants import BY_NAME


class _PatchedSource(importlib.abc.SourceLoader):
    def __init__(self, path: str, text: str) -> None:
        self.path, self.text = path, text

    def get_filename(self, fullname: str) -> str:
        return self.path

    def get_data(self, path: str) -> bytes:  # no path_stats: bytecode caching stays off
        return self.text.encode()


class _Planter(importlib.abc.MetaPathFinder):
    def __init__(self, edits: dict[str, list[tuple[str, str]]]) -> None:
        self.edits, self.stale, self.planted = edits, [], set()

    def find_spec(self, fullname, path=None, target=None):
        if fullname not in self.edits:
            return None
        for finder in sys.meta_path:
            if finder is self or not hasattr(finder, "find_spec"):
                continue
            spec = finder.find_spec(fullname, path, target)
            if spec is not None and spec.origin:
                break
        else:
            return None
        text = open(spec.origin, encoding="utf-8").read()
        for old, new in self.edits[fullname]:
            if old not in text:
                self.stale.append(f"{fullname}: {old!r}")
            text = text.replace(old, new)
        self.planted.add(fullname)
        return importlib.util.spec_from_file_location(fullname, spec.origin, loader=_PatchedSource(spec.origin, text))


MUTANT = BY_NAME[os.environ["PLOC_MUTANT"]] if os.environ.get("PLOC_MUTANT") else None
_planter = None
if MUTANT is not None:
    assert not any(m.startswith("ploc.") for m in sys.modules), "plant before anything of ploc is imported"
    grouped: dict[str, list] = {}
    for module, old, new in MUTANT.edits:
        grouped.setdefault(module, []).append((old, new))
    _planter = _Planter(grouped)
    sys.meta_path.insert(0, _planter)

_failed: list[str] = []


def pytest_runtest_logreport(report):
    if report.failed and report.nodeid not in _failed:
        _failed.append(report.nodeid)


def pytest_sessionfinish(session, exitstatus):
    out = os.environ.get("PLOC_MUTANT_REPORT")
    if not out or _planter is None:
        return
    with open(out, "w") as f:
        json.dump({"mutant": MUTANT.name, "failed": _failed, "stale": _planter.stale,
                   "planted": sorted(_planter.planted), "not_planted": sorted(set(_planter.edits) - _planter.planted),
                   "exitstatus": int(exitstatus)}, f, indent=1)
