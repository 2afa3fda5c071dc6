"""The PLOC paper's other competitors and PLOC's successor (HLBVH, ATRBVH, AAC, H-PLOC), each
against the oracle its paper admits, with oracles written here rather than taken from the code
under test:

- greedy agglomerative clustering by brute force (every pair, every step, this file's own
  float32 surface area) is what AAC with delta >= n, H-PLOC with budget and radius >= n, and
  ATRBVH with one pass and a treelet of every leaf (when it is cheaper than LBVH) must build;
- a recursive binned SAH over single primitives is HLBVH with every Morton bit; HLBVH with no
  bit and ATRBVH with no pass are LBVH; every LBVH subtree inside one coarse cell is a subtree of
  HLBVH;
- H-PLOC's sequential specification and its numpy twin build the same tree bit for bit, and with
  budget >= n H-PLOC is PLOC at the same radius;
- ATRBVH only accepts cheaper treelets, so no pass raises the binary tree's SAH cost;
- property tests (hypothesis) on random scenes: valid trees and deterministic builds.
Scenes are tiny: the whole file runs in seconds.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ploc.reference import Config, build
from ploc.reference.spec.validate import validate
from ploc.reference.spec.vectorized import build_vectorized, morton_codes
from ploc.reference.tools import executions
from ploc.reference.tools.baselines.aac import build_aac, reduction
from ploc.reference.tools.baselines.atrbvh import build_atrbvh
from ploc.reference.tools.baselines.hlbvh import BINS, build_hlbvh
from ploc.reference.tools.baselines.hploc.sequential import build_hploc_sequential
from ploc.reference.tools.baselines.hploc.vectorized import build_hploc
from ploc.reference.tools.baselines.lbvh import build_lbvh

F = np.float32
NEW = ["hlbvh", "atrbvh", "aac-fast", "aac-hq", "hploc", "hploc-sequential"]


def random_boxes(seed: int, n: int, grid: bool = False) -> np.ndarray:
    rng = np.random.default_rng(seed)
    if grid:  # equal boxes on a small lattice: many equal distances and equal codes
        c = rng.integers(0, 3, (n, 3)).astype(np.float32)
        e = np.full((n, 3), 0.25, np.float32)
    else:
        c = rng.random((n, 3), dtype=np.float32)
        e = rng.random((n, 3), dtype=np.float32) * F(0.08)
    return np.stack([c - e, c + e], axis=1)


def frame(boxes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Boxes scaled by 2^-E, E the exponent of the largest magnitude (docs/design.md §7)."""
    scale = F(np.ldexp(1.0, -int(np.frexp(float(np.abs(boxes).max()))[1])))
    return boxes[:, 0] * scale, boxes[:, 1] * scale


def area(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    d = hi - lo
    return F(2) * ((d[..., 0] * d[..., 1] + d[..., 1] * d[..., 2]) + d[..., 2] * d[..., 0])


def cluster_sets(bvh) -> set[frozenset]:
    """The hierarchy as the set of every node's primitives (child order does not matter)."""
    sets = {}
    for v in reversed(range(bvh.node_count)):
        if bvh.left[v] < 0:
            sets[v] = frozenset(bvh.prims[bvh.first[v]:bvh.first[v] + bvh.count[v]].tolist())
        else:
            sets[v] = sets[bvh.left[v]] | sets[bvh.right[v]]
    return set(sets.values())


def greedy_clustering(boxes: np.ndarray) -> tuple[set[frozenset], int]:
    """Brute force: merge the globally closest pair (every pair recomputed) until one cluster is
    left. Returns the clusters and how many steps had a tied minimum (0: the oracle is sharp)."""
    lo, hi = frame(boxes)
    clusters = [(lo[i], hi[i], frozenset([i])) for i in range(len(boxes))]
    out, ties = {c[2] for c in clusters}, 0
    while len(clusters) > 1:
        c_lo = np.array([c[0] for c in clusters])
        c_hi = np.array([c[1] for c in clusters])
        d = area(np.minimum(c_lo[:, None], c_lo[None]), np.maximum(c_hi[:, None], c_hi[None]))
        d[np.tril_indices(len(clusters))] = np.inf
        best = d.min()
        ties += int(np.count_nonzero(d == best) > 1)
        a, b = np.unravel_index(np.argmin(d), d.shape)
        merged = (np.minimum(c_lo[a], c_lo[b]), np.maximum(c_hi[a], c_hi[b]), clusters[a][2] | clusters[b][2])
        clusters = [c for k, c in enumerate(clusters) if k not in (a, b)] + [merged]
        out.add(merged[2])
    return out, ties


def tie_free(seed: int, n: int) -> tuple[np.ndarray, set[frozenset]]:
    boxes = random_boxes(seed, n)
    expected, ties = greedy_clustering(boxes)
    assert ties == 0, "the oracle needs a tie-free scene; pick another seed"
    return boxes, expected


def binary_sah(bvh, boxes: np.ndarray, c_t: float = 3.0, c_i: float = 2.0) -> float:
    """c_T·Σ interior SA + c_I·Σ leaf SA (one primitive per leaf), float64, normalised frame."""
    lo, hi = frame(boxes)
    lo64, hi64 = lo.astype(np.float64), hi.astype(np.float64)
    total = 0.0
    node_lo, node_hi = {}, {}
    for v in reversed(range(bvh.node_count)):
        if bvh.left[v] < 0:
            p = bvh.prims[bvh.first[v]]
            node_lo[v], node_hi[v] = lo64[p], hi64[p]
        else:
            node_lo[v] = np.minimum(node_lo[bvh.left[v]], node_lo[bvh.right[v]])
            node_hi[v] = np.maximum(node_hi[bvh.left[v]], node_hi[bvh.right[v]])
        d = node_hi[v] - node_lo[v]
        sa = 2 * ((d[0] * d[1] + d[1] * d[2]) + d[2] * d[0])
        total += (c_i if bvh.left[v] < 0 else c_t) * sa
    return total


def test_registered_with_their_presets():
    for name in NEW:
        assert executions.get(name).kind == "baseline"
        assert name not in executions.names(), "the PLOC equivalence tests must not compare them"


# AAC (Gu et al. 2013)

def test_aac_reduction_function_is_the_papers():
    for delta, eps in ((4, 0.2), (20, 0.1)):
        assert int(reduction(np.array([delta]), delta, eps)[0]) == delta // 2  # f(δ) = δ/2
        n = np.array([1000])
        c = delta ** (0.5 + eps) / 2
        assert int(reduction(n, delta, eps)[0]) == int(np.ceil(c * 1000 ** (0.5 - eps)))


@pytest.mark.parametrize("case", range(6))
def test_aac_with_delta_at_least_n_is_exact_clustering(case):
    n = 5 + 9 * case
    boxes, expected = tie_free(400 + case, n)
    for delta in (n, n + 7):
        assert cluster_sets(build_aac(boxes, Config(), delta=delta, epsilon=0.1).bvh) == expected


def test_aac_small_delta_is_an_approximation():
    boxes, expected = tie_free(7, 60)
    assert cluster_sets(build_aac(boxes, Config(), delta=4, epsilon=0.2).bvh) != expected


# ATRBVH (Domingues and Pedrini 2015)

@pytest.mark.parametrize("case", range(6))
def test_atrbvh_one_pass_with_a_treelet_of_every_leaf(case):
    """Only the root's subtree holds n primitives, its treelet is every primitive, and the
    clustering replaces LBVH exactly when it is cheaper."""
    n = 6 + 7 * case
    boxes, expected = tie_free(500 + case, n)
    lbvh = build_lbvh(boxes, Config()).bvh
    result = build_atrbvh(boxes, Config(), treelet_size=n, passes=1).bvh
    clustering_cost = sum(binary_sah_of_sets(expected, boxes))
    lbvh_cost = binary_sah(lbvh, boxes)
    assert abs(clustering_cost - lbvh_cost) > 1e-5 * lbvh_cost, "too close to call in float32"
    if clustering_cost < lbvh_cost:
        assert cluster_sets(result) == expected
    else:
        assert result.digest() == lbvh.digest()


def test_atrbvh_oracle_sees_both_outcomes():
    """The oracle above is not vacuous: on most of its scenes the clustering wins."""
    wins = 0
    for case in range(6):
        n = 6 + 7 * case
        boxes, expected = tie_free(500 + case, n)
        wins += sum(binary_sah_of_sets(expected, boxes)) < binary_sah(build_lbvh(boxes, Config()).bvh, boxes)
    assert wins >= 4


def binary_sah_of_sets(sets: set[frozenset], boxes: np.ndarray, c_t: float = 3.0, c_i: float = 2.0):
    lo, hi = frame(boxes)
    for s in sets:
        idx = sorted(s)
        d = hi[idx].max(axis=0).astype(np.float64) - lo[idx].min(axis=0).astype(np.float64)
        yield (c_i if len(idx) == 1 else c_t) * 2 * ((d[0] * d[1] + d[1] * d[2]) + d[2] * d[0])


@pytest.mark.parametrize("case", range(6))
def test_atrbvh_never_raises_the_sah_cost(case):
    boxes = random_boxes(600 + case, 40 + 30 * case, grid=case % 3 == 2)
    costs = [binary_sah(build_atrbvh(boxes, Config(), passes=p).bvh, boxes) for p in range(4)]
    assert all(later <= earlier * (1 + 1e-6) for earlier, later in zip(costs, costs[1:])), costs
    assert costs[-1] < costs[0] or case % 3 == 2


def test_atrbvh_without_passes_is_lbvh():
    boxes = random_boxes(3, 90)
    assert build_atrbvh(boxes, Config(), passes=0).bvh.digest() == build_lbvh(boxes, Config()).bvh.digest()


# HLBVH (Garanzha et al. 2011)

@pytest.mark.parametrize("grid", [False, True])
def test_hlbvh_with_no_top_bits_is_lbvh(grid):
    boxes = random_boxes(11, 150, grid)
    for leaves in ("1", "adaptive"):
        config = Config(leaves=leaves)
        assert build_hlbvh(boxes, config, top_bits=0).bvh.digest() == build_lbvh(boxes, config).bvh.digest()


def binned_sah_oracle(boxes: np.ndarray) -> set[frozenset]:
    """Recursive binned SAH over single primitives, plain loops: BINS bins over the centroid
    bounds per axis, cost SA(L)·n_L + SA(R)·n_R in float32, cheapest (cost, axis, bin) wins,
    the Morton-order median where no bin boundary separates the primitives."""
    lo, hi = frame(boxes)
    _, codes = morton_codes(lo, hi, Config())
    morton_order = sorted(range(len(boxes)), key=lambda p: (int(codes[p]), p))
    c = lo * F(0.5) + hi * F(0.5)
    out = set()

    def split(members: list[int]) -> None:
        out.add(frozenset(members))
        if len(members) == 1:
            return
        best = None
        for axis in range(3):
            values = [c[p, axis] for p in members]
            low, extent = min(values), max(values) - min(values)
            scale = F(BINS) / extent if extent > 0 else F(0)
            bins = [min(int(np.floor((c[p, axis] - low) * scale)), BINS - 1) for p in members]
            for j in range(BINS - 1):
                left = [p for p, b in zip(members, bins) if b <= j]
                right = [p for p, b in zip(members, bins) if b > j]
                if not left or not right:
                    continue
                cost = (area(lo[left].min(axis=0), hi[left].max(axis=0)) * F(len(left))
                        + area(lo[right].min(axis=0), hi[right].max(axis=0)) * F(len(right)))
                if best is None or cost < best[0]:
                    best = (cost, left, right)
        if best is None:
            half = len(members) // 2
            best = (None, members[:half], members[half:])
        split(best[1])
        split(best[2])

    split(morton_order)
    return out


@pytest.mark.parametrize("case", range(5))
def test_hlbvh_with_every_bit_is_binned_sah_over_primitives(case):
    boxes = random_boxes(700 + case, 10 + 25 * case)
    lo, hi = frame(boxes)
    _, codes = morton_codes(lo, hi, Config())
    assert len(set(codes.tolist())) == len(boxes), "every primitive its own cluster: pick another seed"
    assert cluster_sets(build_hlbvh(boxes, Config(), top_bits=30).bvh) == binned_sah_oracle(boxes)


@pytest.mark.parametrize("top_bits", [3, 6, 9, 15])
def test_hlbvh_keeps_lbvh_below_the_cut(top_bits):
    """Every LBVH subtree whose primitives share the top bits is a subtree of HLBVH."""
    boxes = random_boxes(13, 300)
    lo, hi = frame(boxes)
    _, codes = morton_codes(lo, hi, Config())
    cell = codes >> np.uint64(30 - top_bits)
    hlbvh = cluster_sets(build_hlbvh(boxes, Config(), top_bits=top_bits).bvh)
    inside = [s for s in cluster_sets(build_lbvh(boxes, Config()).bvh) if len({int(cell[p]) for p in s}) == 1]
    assert inside and all(s in hlbvh for s in inside)
    assert len(hlbvh - set(inside)) == len({int(x) for x in cell}) - 1, "above the cut: one node per split"


# H-PLOC (Benthin et al. 2024)

@pytest.mark.parametrize("case", range(6))
def test_hploc_with_budget_and_radius_at_least_n_is_exact_clustering(case):
    n = 4 + 9 * case
    boxes, expected = tie_free(800 + case, n)
    for sequential in (False, True):
        builder = build_hploc_sequential if sequential else build_hploc
        assert cluster_sets(builder(boxes, Config(radius=n), budget=n).bvh) == expected


@pytest.mark.parametrize("radius", [1, 4, 14])
@pytest.mark.parametrize("ties", ["robust", "paper"])
def test_hploc_with_budget_at_least_n_is_ploc(radius, ties):
    for case in range(3):
        boxes = random_boxes(850 + case, 80, grid=case == 2)
        config = Config(radius=radius, ties=ties)
        assert cluster_sets(build_hploc(boxes, config, budget=80).bvh) == \
            cluster_sets(build_vectorized(boxes, config).bvh)


def test_hploc_small_budget_builds_another_tree():
    boxes = random_boxes(9, 200)
    assert cluster_sets(build_hploc(boxes, Config(radius=8)).bvh) != \
        cluster_sets(build_vectorized(boxes, Config(radius=8)).bvh)


TWIN_CASES = [(seed, n, grid, budget, radius, ties)
              for seed, (n, grid) in enumerate([(2, False), (3, True), (17, False), (40, True), (75, False),
                                                (120, True), (200, False), (33, True)])
              for budget, radius, ties in [(16, 8, "robust"), (4, 2, "paper"), (1, 1, "robust"), (7, 30, "paper")]]


@pytest.mark.parametrize("seed,n,grid,budget,radius,ties", TWIN_CASES)
def test_hploc_sequential_equals_vectorized(seed, n, grid, budget, radius, ties):
    boxes = random_boxes(900 + seed, n, grid)
    config = Config(radius=radius, ties=ties, leaves="adaptive")
    spec, twin = build_hploc_sequential(boxes, config, budget=budget), build_hploc(boxes, config, budget=budget)
    assert twin.bvh.digest() == spec.bvh.digest() and twin.binary.digest() == spec.binary.digest()
    assert twin.iterations == spec.iterations and twin.extra == spec.extra


# Property tests on random scenes: every builder, valid and deterministic.

@st.composite
def scenes(draw):
    n = draw(st.integers(1, 48))
    lattice = draw(st.booleans())
    coords = st.integers(-3, 3).map(float) if lattice else st.floats(-1e3, 1e3, width=32)
    points = np.array(draw(st.lists(st.tuples(coords, coords, coords), min_size=2 * n, max_size=2 * n)), np.float32)
    points = points.reshape(n, 2, 3)
    return np.stack([points.min(axis=1), points.max(axis=1)], axis=1)


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(boxes=scenes(), impl=st.sampled_from(NEW), leaves=st.sampled_from(["1", "adaptive", "3"]),
       radius=st.integers(1, 20), ties=st.sampled_from(["robust", "paper"]))
def test_every_new_builder_builds_valid_deterministic_trees(boxes, impl, leaves, radius, ties):
    config = Config(radius=radius, ties=ties, leaves=leaves)
    first, second = build(boxes, config, impl=impl), build(boxes, config, impl=impl)
    verdict = validate(first.bvh, boxes)
    assert verdict.valid, f"{impl}: {verdict}"
    assert first.digest == second.digest


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(boxes=scenes(), budget=st.integers(1, 20), radius=st.integers(1, 20), ties=st.sampled_from(["robust", "paper"]))
def test_hploc_twins_agree_on_random_scenes(boxes, budget, radius, ties):
    config = Config(radius=radius, ties=ties)
    assert build_hploc(boxes, config, budget=budget).bvh.digest() == \
        build_hploc_sequential(boxes, config, budget=budget).bvh.digest()


@pytest.mark.parametrize("impl", NEW)
def test_new_builders_on_a_builtin_scene_through_the_cli(impl, capsys):
    import json

    from ploc.reference.cli.main import main

    assert main(["build", "builtin:teaching", "--impl", impl, "--leaves", "adaptive", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["impl"] == impl and report["valid"]


def test_hploc_refuses_a_growing_radius():
    from ploc.reference import ConfigError

    for impl in ("hploc", "hploc-sequential"):
        with pytest.raises(ConfigError, match="radius_schedule"):
            build(random_boxes(1, 20), Config(radius_schedule="grow"), impl=impl)
