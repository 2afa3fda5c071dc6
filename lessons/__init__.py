"""The lessons of PLOC Lab: their order, their folders, and which step each exercise replaces.

Each lesson is a folder `lessons/NN_slug/` with `lesson.md` (the prose, also a page of the docs
site) and `code.py` (runnable: `ploc lesson run N`). A lesson with an exercise also has
`exercise.py`, the learner's template: one function to fill in, which `ploc lesson check N FILE`
calls directly on its step's boundary cases (lessons/boundaries.py) and runs inside the reference
pipeline (lessons/pipeline.py), comparing trace against trace with the reference
(lessons/checker.py). Lessons 9 and 10 trace rays through the trees and put PLOC in its history. Worked solutions live in `lessons/solutions/`, out of the learner's way, and the
test suite checks them.
"""

from __future__ import annotations

import importlib.util
import runpy
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent


@dataclass(frozen=True)
class Exercise:
    """One step the learner writes: the function's name in the template and what it replaces."""

    function: str   # the name the template defines, e.g. "nearest_neighbour"
    step: str       # the pipeline step it replaces (a field of ploc.lessons.pipeline.Steps)
    solution: str   # file name in lessons/solutions/
    summary: str


@dataclass(frozen=True)
class Lesson:
    number: int
    slug: str
    title: str
    exercise: Exercise | None = None

    @property
    def folder(self) -> Path:
        return ROOT / f"{self.number:02d}_{self.slug}"

    @property
    def page(self) -> Path:
        return self.folder / "lesson.md"

    @property
    def code(self) -> Path:
        return self.folder / "code.py"

    @property
    def template(self) -> Path | None:
        return self.folder / "exercise.py" if self.exercise else None

    @property
    def solution(self) -> Path | None:
        return ROOT / "solutions" / self.exercise.solution if self.exercise else None


LESSONS = (
    Lesson(1, "bvh_and_sah", "BVHs and the SAH cost"),
    Lesson(2, "agglomerative_clustering", "Agglomerative clustering and mutual pairs",
           Exercise("merges_at", "merges_at", "02_merges_at.py",
                    "the merge rule: does slot i create the node of a mutual pair?")),
    Lesson(3, "morton_and_search", "Morton codes and the windowed nearest-neighbour search",
           Exercise("nearest_neighbour", "nearest_neighbour", "03_nearest_neighbour.py",
                    "the nearest-neighbour search in the window i-r .. i+r")),
    Lesson(4, "the_ploc_loop", "The PLOC loop: search, merge, compaction",
           Exercise("compaction", "compaction", "04_compaction.py",
                    "the compaction: every surviving cluster's slot in the next array")),
    Lesson(5, "subtree_collapsing", "Subtree collapsing",
           Exercise("collapse_decision", "collapse_decision", "05_collapse_decision.py",
                    "the collapse decision: the two SAH costs and whether a subtree becomes a leaf")),
    Lesson(6, "gpu_versions", "The GPU versions",
           Exercise("pack_key", "pack_key", "06_pack_key.py",
                    "the packed 64-bit key (distance bits, tie code) that atomicMin compares")),
    Lesson(7, "robustness_and_ties", "Numerical robustness and the tie rules",
           Exercise("tie_key", "tie_key", "07_tie_key.py",
                    "the tie rules: which candidate wins at equal distance")),
    Lesson(8, "traces_and_debugging", "Reading a trace and debugging a build"),
    Lesson(9, "rays_and_the_sah", "Tracing rays: the SAH predicts what rays pay"),
    Lesson(10, "history", "From Walter et al. to H-PLOC: a short history"),
)


def get(number: int) -> Lesson:
    from ploc.reference.spec.errors import PlocError

    for lesson in LESSONS:
        if lesson.number == number:
            return lesson
    raise PlocError(f"there is no lesson {number}; the lessons are 1 .. {len(LESSONS)} (see `ploc lesson list`)")


def load_module(path: Path, name: str):
    """Import a Python file by path (lesson folders start with a digit, so they are not packages)."""
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def load_code(number: int):
    """A lesson's code.py as a module, without running its main()."""
    return load_module(get(number).code, f"lesson_{number:02d}_code")


def run_code(number: int) -> None:
    """Run a lesson's code.py as a script (`ploc lesson run N`)."""
    runpy.run_path(str(get(number).code), run_name="__main__")
