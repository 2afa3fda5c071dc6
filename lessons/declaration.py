"""What a lesson's `checks.py` declares about its exercise: `EXERCISE = Exercise(...)`.

An exercise is one function the learner writes. Its declaration says everything the checker
(ploc.lessons.checker) needs, so the checker holds no table of exercises:

    function   the name the template defines, e.g. "nearest_neighbour"
    summary    one line for `ploc lesson list` and the lessons page
    solution   the worked solution's file name in lessons/solutions/
    plug       learner's function -> ploc.reference.spec.sequential.Steps: how it enters the
               specification's build (the build runs the learner's step in its own loop)
    runs       the pipeline runs: Case(scene, Config options), small enough for about a second
    probe      learner's function -> [Probe]: its boundary cases, called directly
    covers     what the boundary cases cover, for the report's "ok" line
    hints      (divergence, reference trace, config) -> [str]: what this step's known mistakes
               look like at a divergence (the checker adds the window and merge facts itself)
    answers    regular expressions of the answer's own words (its code or an equivalent rule);
               tests/test_lessons.py fails when one is reachable before the exercise
    quoted_wrong  the deliberately wrong solution whose checker report the lesson's page shows
    judge      an exercise that is no Python step (a shader, a whole loop) gives its own
               judge(number, path, options) -> CheckResult instead of plug/runs/probe
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Callable

from ploc.reference import Config
from ploc.reference.spec import sequential


@dataclass(frozen=True)
class Case:
    scene: str
    options: dict = field(default_factory=dict)

    @property
    def config(self) -> Config:
        return Config(**self.options)

    def __str__(self) -> str:
        c = self.config
        extra = f", leaves {c.leaves}" if c.collapses else ""
        return f"{self.scene} (r = {c.radius}, ties {c.ties}{extra})"


def cases(*rows) -> tuple[Case, ...]:
    return tuple(Case(scene, dict(options)) for scene, options in rows)


@dataclass(frozen=True)
class Exercise:
    function: str
    summary: str
    solution: str
    plug: Callable | None = None
    runs: tuple[Case, ...] = ()
    probe: Callable | None = None
    covers: Callable[[], str] = lambda: ""
    hints: Callable = lambda divergence, reference, config: []
    answers: tuple[str, ...] = ()
    quoted_wrong: str | None = None   # the wrong variant (lessons/solutions/wrong/) whose report the page quotes
    template: str = "exercise.py"
    judge: Callable | None = None


def replace_step(name: str) -> Callable:
    """The plug of an exercise that is one of the specification's steps, by its field name."""
    def plug(function) -> sequential.Steps:
        return dataclasses.replace(sequential.SPEC, **{name: function})
    return plug
