"""The lessons of PLOC Lab, found by one registry: a lesson is a folder, and the folder declares it.

Each lesson is a package `lessons/lessonNN_slug/` holding

- `__init__.py`: `TITLE = "..."` (the number and the slug come from the folder's name);
- `lesson.md`: the prose, also the site page `lessons/NN_slug.md`;
- `code.py`: runnable (`ploc lesson run N`), importable as `ploc.lessons.lessonNN_slug.code`;
- for a lesson with an exercise: `exercise.py` (the learner's template: one function to fill in)
  and `checks.py`, which declares `EXERCISE = Exercise(...)` (ploc.lessons.exercise): the function,
  how it plugs into the specification's build, the pipeline runs, the boundary cases (probes) and
  the hints for known mistakes. `ploc lesson check N FILE` (ploc.lessons.checker) reads nothing
  else, so adding an exercise is one folder and no table to edit.

Worked solutions live in `lessons/solutions/`, out of the learner's way (the test suite checks
them), deliberately wrong ones in `lessons/solutions/wrong/`.
"""

from __future__ import annotations

import importlib
import importlib.machinery
import importlib.util
import re
import runpy
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

ROOT = Path(__file__).resolve().parent
FOLDER = re.compile(r"lesson(\d\d)_([a-z0-9_]+)$")


@dataclass(frozen=True)
class Lesson:
    number: int
    slug: str
    title: str

    @property
    def package(self) -> str:
        return f"{__name__}.{self.folder.name}"

    @property
    def folder(self) -> Path:
        return ROOT / f"lesson{self.number:02d}_{self.slug}"

    @property
    def name(self) -> str:
        """The lesson's name on the site and in links: NN_slug (the page is lessons/NN_slug.md)."""
        return f"{self.number:02d}_{self.slug}"

    @property
    def page(self) -> Path:
        return self.folder / "lesson.md"

    @property
    def code(self) -> Path:
        return self.folder / "code.py"

    @cached_property
    def exercise(self):
        """The lesson's `checks.EXERCISE` (ploc.lessons.declaration.Exercise), or None."""
        if not (self.folder / "checks.py").is_file():
            return None
        return importlib.import_module(f"{self.package}.checks").EXERCISE

    @property
    def template(self) -> Path | None:
        return self.folder / self.exercise.template if self.exercise else None

    @property
    def solution(self) -> Path | None:
        return ROOT / "solutions" / self.exercise.solution if self.exercise else None


def discover() -> tuple[Lesson, ...]:
    """Every lesson folder, in order; a gap or a duplicate number is an error in the tree."""
    found = []
    for folder in sorted(ROOT.iterdir()):
        match = FOLDER.match(folder.name)
        if match is None or not (folder / "__init__.py").is_file():
            continue
        package = importlib.import_module(f"{__name__}.{folder.name}")
        found.append(Lesson(int(match[1]), match[2], package.TITLE))
    numbers = [x.number for x in found]
    if numbers != list(range(1, len(found) + 1)):
        raise RuntimeError(f"the lesson folders in {ROOT} are numbered {numbers}, not 1 .. {len(found)}")
    return tuple(found)


LESSONS = discover()


def get(number: int) -> Lesson:
    from ploc.reference.spec.errors import PlocError

    for lesson in LESSONS:
        if lesson.number == number:
            return lesson
    raise PlocError(f"there is no lesson {number}; the lessons are 1 .. {len(LESSONS)} (see `ploc lesson list`)")


def load_module(path: Path, name: str):
    """Import a Python file by path (a learner's file, a solution), whatever its name ends with."""
    loader = importlib.machinery.SourceFileLoader(name, str(path))
    spec = importlib.util.spec_from_file_location(name, path, loader=loader)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def load_code(number: int):
    """A lesson's code.py as a module, without running its main()."""
    return importlib.import_module(f"{get(number).package}.code")


def run_code(number: int, argv: list[str] | tuple = ()) -> None:
    """Run a lesson's code.py as a script (`ploc lesson run N [ARG ...]`), `argv` as its arguments."""
    import sys

    code = str(get(number).code)
    saved, sys.argv = sys.argv, [code, *argv]
    try:
        runpy.run_path(code, run_name="__main__")
    finally:
        sys.argv = saved
