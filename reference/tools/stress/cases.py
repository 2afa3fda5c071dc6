"""The stress cases: small, deterministic scenes of what real inputs contain and builders break on.

Each case generates one primitive array (float64 arithmetic, one cast to float32, a fixed seed),
names the configs it is built with, and may state an expectation that proves the case stresses
what it claims (e.g. that the root's surface area really overflows float32 in input
coordinates). The runner (runner.py) builds every case with every registered PLOC execution.
Sizes stay small (at most a few hundred primitives) because the sequential specification, in
plain Python, builds every case too; the `paper` tie rule on copies needs N - 1 iterations.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ploc.reference.spec.config import Config
from ploc.reference.spec.geometry import surface_area
from ploc.reference.spec.scene import box_triangles

F32_MAX = float(np.finfo(np.float32).max)
F32_TINY = float(np.finfo(np.float32).tiny)  # smallest normal float32, 2^-126
F32_DENORM_MIN = float(np.float32(2.0**-149))

# Every case runs with these: the defaults, both leaf modes, the other tie rule with a small
# window, 63-bit codes, and the opt-in options of the specification (each changes the codes or
# the search, so each execution must mirror it).
STANDARD = (
    Config(),
    Config(leaves="adaptive"),
    Config(ties="paper", radius=3, leaves="4"),
    Config(morton_bits=63, leaves="adaptive"),
    Config(morton_axes="nonflat"),
    Config(morton_extended=True, leaves="adaptive"),
    Config(radius_schedule="grow"),
)

Expectation = Callable[[list, np.ndarray], "str | None"]  # (reference results, primitives) -> problem


@dataclass(frozen=True)
class StressCase:
    name: str
    group: str
    what: str
    make: Callable[[], np.ndarray]
    configs: tuple[Config, ...] = STANDARD
    expect: Expectation | None = None

    def primitives(self) -> np.ndarray:
        return np.ascontiguousarray(self.make(), dtype=np.float32)


def _rng(name: str) -> np.random.Generator:
    return np.random.default_rng(sum(name.encode()))


def _boxes(lo, hi) -> np.ndarray:
    lo, hi = np.asarray(lo, np.float64), np.asarray(hi, np.float64)
    return np.stack([np.minimum(lo, hi), np.maximum(lo, hi)], axis=1)


def _input_area(primitives: np.ndarray) -> np.float32:
    """Root surface area in input coordinates, float32: what a builder without a frame computes."""
    with np.errstate(over="ignore", under="ignore"):
        flat = primitives.reshape(-1, 3)
        return surface_area(flat.min(axis=0), flat.max(axis=0))


# Expectations: each returns a problem or None.

def _expect_input_area(kind: str) -> Expectation:
    def check(results, primitives):
        area = _input_area(primitives)
        ok = np.isinf(area) if kind == "overflows" else area == 0
        return None if ok else f"the root's float32 area in input coordinates is {area}, expected it {kind}"
    return check


def _expect_exponent(exponent: int) -> Expectation:
    def check(results, primitives):
        got = results[0].output.frame_exponent
        return None if got == exponent else f"frame exponent {got}, expected {exponent}"
    return check


def _expect_subnormal_distances(results, primitives):
    d = results[0].trace.arrays["iterations/distance"]
    return None if np.any((d > 0) & (d < F32_TINY)) else "no distance fell in the subnormal range"


def _expect_zero_distances(results, primitives):
    d = results[0].trace.arrays["iterations/distance"]
    distinct = len(np.unique(primitives.reshape(len(primitives), -1), axis=0))
    if distinct != len(primitives):
        return f"only {distinct} distinct boxes of {len(primitives)}: float32 merged them"
    return None if np.any(d == 0) else "no distance underflowed to 0"


def _expect_log_iterations(results, primitives):
    n = len(primitives)
    bound = math.ceil(math.log2(n)) + 2
    for result in results:
        config = result.config
        if config.ties == "robust" and config.radius_schedule == "fixed" and result.iterations > bound:
            return f"robust ties took {result.iterations} iterations for {n} copies (bound {bound})"
        if config.ties == "paper" and result.iterations != n - 1:
            return f"paper ties took {result.iterations} iterations for {n} copies, expected N - 1 = {n - 1}"
    return None


def _expect_one_30bit_code(results, primitives):
    for result in results:
        if result.config.morton_bits == 30 and not result.config.morton_extended:
            codes = result.trace.arrays["morton/codes"][2:]  # all but the two frame-setting points
            if len(np.unique(codes)) != 1:
                return f"{len(np.unique(codes))} distinct 30-bit codes, expected one (a collision)"
        if result.config.morton_bits == 63:
            codes = result.trace.arrays["morton/codes"][2:]
            if len(np.unique(codes)) < len(codes) // 2:
                return "63-bit codes did not separate the colliding primitives"
    return None


def _expect_same_tree(results, primitives):
    digests = {r.digest for r in results}
    return None if len(digests) == 1 else f"radius {[r.config.radius for r in results]} gave {len(digests)} trees"


# Generators: limits of float32.

def span_float32_max():
    rng = _rng("span")
    corners = rng.uniform(-F32_MAX, F32_MAX, (63, 2, 3))
    return np.concatenate([_boxes(corners[:, 0], corners[:, 1]), [[[-F32_MAX] * 3, [F32_MAX] * 3]]])


def near_1e38():
    return _rng("1e38").uniform(-1e38, 1e38, (100, 3, 3))


def tiny_1e30():
    rng = _rng("tiny")
    return rng.uniform(0, 1e-30, (100, 1, 3)) + rng.uniform(0, 1e-31, (100, 3, 3))


def subnormal_coordinates():
    rng = _rng("subnormal")
    return rng.uniform(0, 1e-39, (100, 1, 3)) + rng.uniform(0, 1e-41, (100, 3, 3))


def smallest_subnormals():
    # Coordinates 0 .. 7 times 2^-149: only eight distinct values, every one subnormal.
    return _rng("denorm").integers(0, 8, (64, 3, 3)) * F32_DENORM_MIN


def far_offset_1e7():
    # float32 spacing at 1e7 is 1, so the 1e-3 detail rounds away: every vertex lands on 1e7 + k.
    rng = _rng("offset")
    return 1e7 + rng.uniform(0, 1e-3, (100, 3, 3)) + rng.integers(0, 3, (100, 1, 3))


def mixed_building_screws():
    rng = _rng("mixed")
    floors = np.arange(8)
    building = box_triangles(np.column_stack([np.zeros(8), np.zeros(8), floors * 1250.0]),
                             np.column_stack([np.full(8, 1e4), np.full(8, 8e3), floors * 1250.0 + 1200.0]))
    anchors = np.column_stack([rng.uniform(0, 1e4, 8), np.zeros(8), rng.uniform(0, 1e4, 8)])
    screws = anchors[:, None, None, :] + rng.uniform(0, 1e-3, (8, 20, 3, 3))
    return np.concatenate([building, screws.reshape(-1, 3, 3)])


def subnormal_distances():
    # A unit object fixes the frame; clusters of 1e-21 boxes near the origin (where float32 still
    # resolves them) have union areas near 1e-40, in the subnormal range: an execution that
    # flushes subnormals to zero would see ties where the specification sees an order.
    rng = _rng("subdist")
    unit = _boxes(rng.uniform(0.5, 1, (16, 3)), rng.uniform(0.5, 1, (16, 3)))
    centres = np.repeat(rng.uniform(0, 1e-19, (4, 3)), 24, axis=0) + rng.uniform(0, 4e-21, (96, 3))
    return np.concatenate([unit, _boxes(centres, centres + rng.uniform(1e-21, 3e-21, (96, 3)))])


def area_underflow():
    # Groups of distinct 1e-25 boxes near the origin of a unit scene: their union areas
    # underflow to exactly 0 although the boxes differ.
    rng = _rng("underflow")
    centres = np.repeat(rng.uniform(0, 1e-20, (25, 3)), 4, axis=0) + rng.uniform(0, 1e-25, (100, 3))
    return np.concatenate([_boxes([[0, 0, 0]], [[1, 1, 1]]), _boxes(centres, centres + 1e-25)])


def negative_far():
    rng = _rng("negative")
    return -1e30 + rng.uniform(0, 1e29, (100, 1, 3)) + rng.uniform(0, 1e27, (100, 3, 3))


def signed_zeros():
    rng = _rng("zeros")
    signs = rng.choice([-1.0, 1.0], (64, 3, 3))
    values = rng.choice([0.0, 1.0, 2.0], (64, 3, 3))
    return signs * values  # -0.0 and +0.0 both appear; the scene boundary makes them +0.0


# Generators: degenerate geometry.

def zero_area_triangles():
    rng = _rng("collinear")
    a, b = rng.uniform(0, 1, (128, 3)), rng.uniform(0, 1, (128, 3))
    t = rng.uniform(0, 1, (128, 1))
    return np.stack([a, b, a + t * (b - a)], axis=1)


def points():
    return np.repeat(_rng("points").uniform(-1, 1, (128, 1, 3)), 3, axis=1)


def needles():
    rng = _rng("needles")
    lo = rng.uniform(0, 1, (128, 3))
    length = np.where(np.arange(3) == rng.integers(0, 3, (128, 1)), 1.0, 1e-6)
    return _boxes(lo, lo + length)


def all_identical():
    return np.repeat([[[0.1, 0.2, 0.3], [0.9, 0.25, 0.35], [0.4, 0.8, 0.6]]], 100, axis=0)


def many_duplicates():
    rng = _rng("duplicates")
    distinct = rng.uniform(0, 1, (16, 3, 3))
    return np.repeat(distinct, 8, axis=0)[rng.permutation(128)]


def centroids_on_a_diagonal():
    rng = _rng("diagonal")
    t = rng.uniform(0, 1, (128, 1)) * np.ones((1, 3))
    half = rng.uniform(1e-3, 0.05, (128, 3))
    return _boxes(t - half, t + half)


def centroids_on_an_axis():
    rng = _rng("axis")
    c = np.column_stack([rng.uniform(0, 1, 128), np.full(128, 0.5), np.full(128, 0.5)])
    half = rng.uniform(1e-3, 0.05, (128, 3))
    return _boxes(c - half, c + half)


def centroids_in_a_plane():
    rng = _rng("plane")
    c = np.column_stack([rng.uniform(0, 1, (200, 2)), np.full(200, 0.25)])
    half = rng.uniform(1e-3, 0.05, (200, 3))
    return _boxes(c - half, c + half)


def perfect_grid():
    cells = np.stack(np.meshgrid(np.arange(8), np.arange(8), np.arange(4), indexing="ij"), -1).reshape(-1, 3)
    return _boxes(cells, cells + 1.0)


def lattice_of_points():
    cells = np.stack(np.meshgrid(np.arange(6), np.arange(6), np.arange(6), indexing="ij"), -1).reshape(-1, 3)
    return _boxes(cells, cells)


def morton_collisions_30():
    # Two points set the centroid bounds to [0, 1]; 200 distinct boxes sit inside one 30-bit cell
    # (1/1024 wide per axis) but spread over many 63-bit cells (1/2^21).
    rng = _rng("collide")
    c = 0.5 + rng.uniform(0.05, 0.9, (200, 3)) / 1024
    half = rng.uniform(1e-7, 1e-6, (200, 3))
    return np.concatenate([_boxes([[0, 0, 0], [1, 1, 1]], [[0, 0, 0], [1, 1, 1]]), _boxes(c - half, c + half)])


def points_on_a_line():
    rng = _rng("line")
    x = rng.uniform(0, 1, 96)
    c = np.column_stack([x, np.zeros(96), np.zeros(96)])
    return _boxes(c, c + np.array([1e-3, 0, 0]))  # every area is 0: the collapse has nothing to weigh


def one_point():
    return np.full((64, 2, 3), 0.75)


def random_triangles(n: int):
    def make():
        rng = _rng(f"random{n}")
        return rng.uniform(0, 1, (n, 1, 3)) + rng.uniform(-0.05, 0.05, (n, 3, 3))
    make.__name__ = f"random_{n}"
    return make


SIZES = (1, 2, 3, 31, 32, 33, 255, 256, 257)

CASES: tuple[StressCase, ...] = (
    StressCase("span_float32_max", "limits", "boxes spanning +-3.4e38: SA overflows float32 in input coordinates",
               span_float32_max, expect=lambda r, p: _expect_input_area("overflows")(r, p) or _expect_exponent(126)(r, p)),
    StressCase("near_1e38", "limits", "triangles with coordinates up to +-1e38", near_1e38,
               expect=_expect_input_area("overflows")),
    StressCase("tiny_1e-30", "limits", "a scene of extent 1e-30: SA underflows to 0 in input coordinates",
               tiny_1e30, expect=_expect_input_area("underflows to 0")),
    StressCase("subnormal_coordinates", "limits", "coordinates near 1e-39, all subnormal: the frame scale clamps at 2^126",
               subnormal_coordinates, expect=_expect_exponent(-126)),
    StressCase("smallest_subnormals", "limits", "coordinates 0..7 x 2^-149, the smallest float32 values",
               smallest_subnormals, expect=_expect_exponent(-126)),
    StressCase("far_offset_1e7", "limits", "1e-3 detail at a 1e7 offset (float32 keeps steps of 1 there)",
               far_offset_1e7),
    StressCase("mixed_building_screws", "limits", "a 1e4 building with 1e-3 screws", mixed_building_screws),
    StressCase("subnormal_distances", "limits", "1e-20 boxes in a unit scene: union areas in the subnormal range",
               subnormal_distances, expect=_expect_subnormal_distances),
    StressCase("area_underflow", "limits", "distinct 1e-25 boxes whose areas underflow to exactly 0",
               area_underflow, expect=_expect_zero_distances),
    StressCase("negative_far", "limits", "everything near -1e30", negative_far),
    StressCase("signed_zeros", "limits", "-0.0 and +0.0 mixed in the input", signed_zeros),
    StressCase("zero_area_triangles", "degenerate", "triangles with collinear vertices", zero_area_triangles),
    StressCase("points", "degenerate", "triangles whose three vertices coincide", points),
    StressCase("needles", "degenerate", "boxes 1 long and 1e-6 wide along random axes", needles),
    StressCase("all_identical", "degenerate", "100 copies of one triangle: every distance ties", all_identical,
               expect=_expect_log_iterations),
    StressCase("many_duplicates", "degenerate", "16 triangles, 8 copies each, shuffled", many_duplicates),
    StressCase("centroids_on_a_diagonal", "degenerate", "centroids on the line x = y = z", centroids_on_a_diagonal),
    StressCase("centroids_on_an_axis", "degenerate", "centroids on a line parallel to x (two flat axes)",
               centroids_on_an_axis),
    StressCase("centroids_in_a_plane", "degenerate", "centroids in the plane z = 0.25 (one flat axis)",
               centroids_in_a_plane),
    StressCase("perfect_grid", "degenerate", "an 8 x 8 x 4 grid of equal unit boxes: ties everywhere", perfect_grid),
    StressCase("lattice_of_points", "degenerate", "a 6 x 6 x 6 lattice of points: zero areas along every row",
               lattice_of_points),
    StressCase("morton_collisions_30", "degenerate", "200 distinct boxes inside one 30-bit Morton cell",
               morton_collisions_30, expect=_expect_one_30bit_code),
    StressCase("points_on_a_line", "degenerate", "boxes on one axis-parallel line: every surface area is 0",
               points_on_a_line),
    StressCase("one_point", "degenerate", "64 primitives at one point", one_point),
    *(StressCase(f"n={n}", "sizes", f"{n} random triangles", random_triangles(n)) for n in SIZES),
    StressCase("radius_1", "radius", "radius 1: the smallest window", random_triangles(100),
               configs=(Config(radius=1), Config(radius=1, ties="paper"), Config(radius=1, leaves="adaptive"),
                        Config(radius=1, morton_bits=63, leaves="2"))),
    StressCase("radius_above_n", "radius", "radius 1000 > N = 50: the same tree as radius N - 1", random_triangles(50),
               configs=(Config(radius=1000), Config(radius=49), Config(radius=10**6)), expect=_expect_same_tree),
)


def case_names() -> list[str]:
    return [case.name for case in CASES]


def get_case(name: str) -> StressCase:
    for case in CASES:
        if case.name == name:
            return case
    raise KeyError(name)
