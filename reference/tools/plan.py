"""The build plan (docs/design.md §6): look at the scene, decide what to run, and say why.

A plan is made before every build. Each decision is one of two kinds:
- a skip that cannot change the tree: the trivial path for N <= 2, the radius clamped to the
  cluster count (a wider window sees the same clusters), collapsing skipped where it is provably
  the identity (one primitive per leaf; N <= 2, where the root's children are single primitives;
  adaptive leaves on a scene whose surface areas are all 0, where no leaf cost is below an
  interior cost). tests/test_plan.py checks each against the full pipeline, digest for digest;
- a choice the user delegated with `auto` (the execution; `morton_bits` and `morton_axes`
  through `build(..., auto=...)`): these may change the tree, and are made from measurements of
  this scene (code crowding, flat axes) with thresholds measured by `ploc stress --bench plan`
  (docs/benchmarks-stress.md says what each skip and choice saves or costs).
`ploc build --explain` prints the plan; `--json` includes it, measurements and all.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ploc.reference.tools import executions
from ploc.reference.spec import morton
from ploc.reference.spec.config import Config
from ploc.reference.spec.geometry import centroid, frame_exponent, frame_scale, surface_area

AUTO = "auto"
AUTO_FIELDS = ("morton_bits", "morton_axes")  # Config fields a caller may leave to the plan

# Below this many primitives the sequential specification beats the numpy twin (array set-up
# dominates): the crossover at r = 14 measured between 16 and 48 on the 2-core lab machine
# (`ploc stress --bench plan`, docs/benchmarks-stress.md).
SEQUENTIAL_BELOW = 32
# `auto` prefers these executions, fastest first, from the given size when registered, usable
# here and accepting the config. native was measured fastest at every size, N = 1 included (about
# 30 us against the specification's 43 us). The CUDA threshold is not measured (no GPU here): a
# launch is assumed to pay off from 2^15 primitives; `ploc stress --bench plan` on a GPU machine
# prints the crossover to set it by.
AUTO_PREFERENCE = (("cuda", 1 << 15), ("native", 1))
# gl never comes from `auto`: on machines without a GPU it runs on llvmpipe, a CPU emulation.
# 63-bit codes when more than this fraction of the primitives sit in crowded 30-bit cells.
CROWDED_FRACTION = 0.01


@dataclass
class Plan:
    impl: str
    primitives: int
    radius: int                   # the radius the execution runs with (clamped)
    config: Config                # the build's parameters, every auto field resolved
    collapse: bool                # whether subtree collapsing runs
    decisions: list[tuple[str, str]] = field(default_factory=list)  # (what, why)
    measurements: dict = field(default_factory=dict)

    @property
    def run_config(self) -> Config:
        """What the execution is called with: the radius clamped, a skipped collapse as leaves 1."""
        return self.config.replace(radius=self.radius, leaves=self.config.leaves if self.collapse else "1")

    def to_json(self) -> dict:
        return {"impl": self.impl, "primitives": self.primitives, "radius": self.radius,
                "config": self.config.to_json(), "collapse": self.collapse, "measurements": self.measurements,
                "decisions": [{"decision": d, "reason": r} for d, r in self.decisions]}

    def explain(self) -> str:
        lines = [f"plan for {self.primitives} primitives: run {self.impl!r}"]
        lines += [f"  - {d}: {r}" for d, r in self.decisions]
        return "\n".join(lines)


def make_plan(boxes: np.ndarray, config: Config, impl: str = AUTO, auto=()) -> Plan:
    """The plan for building (N, 2, 3) `boxes` with `config`; `auto` names the AUTO_FIELDS whose
    configured value is only a default that the plan may replace."""
    from ploc.reference.spec.errors import ConfigError

    n = len(boxes)
    unknown = set(auto) - set(AUTO_FIELDS)
    if unknown:
        raise ConfigError(f"only {', '.join(AUTO_FIELDS)} can be chosen by the plan, not {', '.join(sorted(unknown))}")
    decisions: list[tuple[str, str]] = []
    measurements: dict = {}
    if impl != AUTO:
        executions.get(impl)
    if n <= 2:
        decisions.append(("trivial path", f"N = {n}: {'a single leaf' if n == 1 else 'one merge'}, no search needed"))
    radius = min(config.radius, max(n - 1, 1))
    if radius < config.radius:
        decisions.append((f"radius clamped to {radius}", f"only {n} clusters exist; a wider window sees the same clusters"))

    frame = _MortonProbe(boxes, config.radius)
    config = _choose_morton_bits(config, "morton_bits" in auto, n, radius, frame, decisions, measurements)
    config = _choose_morton_axes(config, "morton_axes" in auto, frame, decisions, measurements)
    collapse = _choose_collapse(config, n, frame, decisions, measurements)
    plan = Plan(impl=impl, primitives=n, radius=radius, config=config, collapse=collapse,
                decisions=decisions, measurements=measurements)
    if impl == AUTO:
        plan.impl, why = _auto_impl(n, plan.run_config)
    else:
        why = "chosen by the user"
    decisions.insert(0, (f"execution {plan.impl}", why))
    return plan


def _auto_impl(n: int, run_config: Config) -> tuple[str, str]:
    """(execution, why): by size, by what this machine runs, and by what each implements."""
    trivial = "the trivial path, " if n <= 2 else ""
    skipped = []
    for name, smallest in AUTO_PREFERENCE:
        if n < smallest or name not in executions.REGISTRY or executions.get(name).unavailable() is not None:
            continue
        refusal = executions.get(name).refusal(run_config)
        if refusal is None:
            return name, f"auto: {trivial}the fastest execution available here for {n} primitives"
        skipped.append(f"{name} refuses this config ({refusal})")
    passed_over = f"; {'; '.join(skipped)}" if skipped else ""
    if n < SEQUENTIAL_BELOW:
        return "sequential", f"auto: {trivial}below {SEQUENTIAL_BELOW} primitives the plain loops beat numpy's " \
                             f"per-array overhead (measured crossover){passed_over}"
    return "vectorized", f"auto: the fastest execution available here{passed_over}"


class _MortonProbe:
    """What the Morton and collapse choices look at, computed once and only when needed."""

    def __init__(self, boxes: np.ndarray, radius: int) -> None:
        self.boxes, self.radius = boxes, radius
        self._frames: dict[int, morton.MortonFrame] = {}

    def frame_boxes(self):
        s = frame_scale(frame_exponent(self.boxes))
        return self.boxes[:, 0] * s, self.boxes[:, 1] * s

    def morton_frame(self, morton_bits: int):
        """The scene's Morton frame (its zero scales are the flat axes the executions will see)."""
        if morton_bits not in self._frames:
            c = centroid(*self.frame_boxes())
            self._frames[morton_bits] = morton.make_frame(c.min(axis=0), c.max(axis=0), morton_bits)
        return self._frames[morton_bits]

    def root_area(self) -> np.float32:
        """SA of the root box in the normalised frame: the number the collapse starts from."""
        lo, hi = self.frame_boxes()
        return surface_area(lo.min(axis=0), hi.max(axis=0))

    def crowding(self) -> tuple[float, int]:
        """(fraction of primitives in a crowded 30-bit cell, the most primitives a cell holds that
        63-bit codes tell apart; when no cell exceeds the window, simply the most in one cell).

        A 30-bit cell is crowded when it holds more than 2r + 1 primitives that 63-bit codes tell
        apart: inside it the sort keeps input order, and a window of radius r cannot see past
        2r + 1 neighbours to repair it. Identical centroids do not count (no code separates them).
        """
        c = centroid(*self.frame_boxes())
        lo, hi = c.min(axis=0), c.max(axis=0)
        codes30 = morton.codes_array(c, morton.make_frame(lo, hi, 30), 30)
        window = 2 * self.radius + 1
        cells, members = np.unique(codes30, return_counts=True)
        big = cells[members > window]  # only a cell with more members than the window can be crowded
        if big.size == 0:
            return 0.0, int(members.max())
        inside = np.isin(codes30, big)
        codes63 = morton.codes_array(c[inside], morton.make_frame(lo, hi, 63), 63)
        order = np.lexsort((codes63, codes30[inside]))
        a, b = codes30[inside][order], codes63[order]
        new_cell = np.concatenate([[True], a[1:] != a[:-1]])
        new_code = new_cell | np.concatenate([[True], b[1:] != b[:-1]])
        cell = np.cumsum(new_cell) - 1
        distinct = np.bincount(cell, weights=new_code)
        crowded = distinct > window
        return float(np.bincount(cell)[crowded].sum() / len(c)), int(distinct.max())


def _choose_morton_bits(config, auto, n, radius, probe, decisions, measurements) -> Config:
    if not auto:
        decisions.append((f"{config.morton_bits}-bit Morton codes", "as configured"))
        return config
    if n <= radius + 1:
        decisions.append(("30-bit Morton codes", f"auto: N <= r + 1, so every window holds every cluster and "
                                                 "the code length cannot change what a search sees"))
        return config.replace(morton_bits=30)
    start = time.perf_counter()
    fraction, largest = probe.crowding()
    measurements.update(crowded_fraction=fraction, most_codes_in_one_cell=largest,
                        crowding_probe_seconds=time.perf_counter() - start)
    crowded = (f"{fraction:.1%} of the primitives sit in 30-bit cells holding more than 2r + 1 = "
               f"{2 * probe.radius + 1} that 63-bit codes tell apart (up to {largest} in one cell)")
    if fraction > CROWDED_FRACTION:
        decisions.append(("63-bit Morton codes", f"auto: {crowded}; the window cannot repair their input order"))
        return config.replace(morton_bits=63)
    decisions.append(("30-bit Morton codes", f"auto: only {crowded}"))
    return config.replace(morton_bits=30)


def _choose_morton_axes(config, auto, probe, decisions, measurements) -> Config:
    if not auto and config.morton_axes == "all":
        return config  # nothing to look at: the codes use every axis, as configured
    scale = probe.morton_frame(config.morton_bits).scale
    flat = [axis for axis, s in zip("xyz", scale) if s == 0]
    measurements["flat_axes"] = flat
    spreading = [axis for axis in "xyz" if axis not in flat]
    if not flat:
        if auto:
            decisions.append(("all axes in the codes", "auto: no axis is flat"))
        return config.replace(morton_axes="all") if auto else config
    names = "".join(flat)
    gain = (f"its bits go to {', '.join(spreading)}" if spreading else "every code is 0 (a point scene)")
    if auto and config.morton_extended:
        decisions.append((f"flat {names} kept in the codes", "auto: extended Morton codes lay the bits out themselves"))
        return config
    decisions.append((f"flat axis {names} left out of the codes", f"{'auto: ' if auto else ''}{gain}"))
    return config.replace(morton_axes="nonflat")


def _choose_collapse(config, n, probe, decisions, measurements) -> bool:
    if not config.collapses:
        decisions.append(("collapse skipped", "one primitive per leaf: the binary tree is the result"))
        return False
    if n <= 2:
        decisions.append(("collapse skipped", f"N = {n}: the root is never a leaf and its children are single "
                                              "primitives, so collapsing leaves the tree as it is"))
        return False
    if config.leaves == "adaptive":
        area = float(probe.root_area())
        measurements["root_area_in_frame"] = area
        if area == 0.0:
            decisions.append(("collapse skipped", "every surface area is 0 (the boxes lie on one axis-parallel "
                                                  "line): no leaf cost is below an interior cost"))
            return False
    decisions.append((f"collapse ({config.leaves})", "multi-primitive leaves were asked for"))
    return True
