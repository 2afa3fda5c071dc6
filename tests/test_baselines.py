"""The baselines (reference/tools/baselines/): valid trees everywhere, each against its own oracle.

- every baseline passes the validator on the built-in and the shared scenes;
- LBVH against a recursive radix-tree split (the highest differing bit of (code, position));
- full-sweep SAH against a plain recursive full sweep with the same tie rule;
- exact agglomerative clustering against an O(n^3) brute force: identical trees;
- Walter's lemma: PLOC with r >= n - 1 builds exact clustering's hierarchy on tie-free scenes.
"""

from __future__ import annotations

import numpy as np
import pytest

from ploc.reference import Config, ConfigError
from ploc.reference import build
from ploc.reference.tools import executions
from ploc.reference.tools.baselines.exact import build_exact
from ploc.reference.tools.baselines.lbvh import build_lbvh, common_prefix
from ploc.reference.tools.baselines.sweep import build_sweep
from ploc.reference.tools.baselines.tree import canonical_binary
from ploc.reference.spec.geometry import F32, centroid, frame_exponent, frame_scale, surface_area_xyz
from ploc.reference.spec.vectorized import morton_codes
from tests.conftest import cached_build, scene
from tests.helpers import assert_valid

BUILTINS = ["builtin:teaching", "builtin:city", "builtin:random", "builtin:room", "builtin:copies",
            "builtin:airplane", "builtin:ant", "builtin:nut"]
SHARED = ["shared:teapot", "shared:bunny", "shared:sponza_dabrovic", "shared:dream_apartment",
          "shared:dragon_res2", "shared:igea"]


def random_boxes(seed: int, n: int, grid: bool = False) -> np.ndarray:
    rng = np.random.default_rng(seed)
    if grid:  # many equal distances: equal boxes on a lattice
        c = rng.integers(0, 3, (n, 3)).astype(np.float32)
        e = np.full((n, 3), 0.25, np.float32)
    else:
        c = rng.random((n, 3), dtype=np.float32)
        e = rng.random((n, 3), dtype=np.float32) * np.float32(0.1)
    return np.stack([c - e, c + e], axis=1)


def test_registered_as_baselines():
    assert executions.names("baseline")[:3] == ["lbvh", "sweep", "exact"]  # the paper's others follow
    assert not set(executions.names()) & set(executions.names("baseline")), "the equivalence tests must not compare them"


@pytest.mark.parametrize("impl", ["lbvh", "sweep", "exact"])
def test_trace_recording_is_refused(impl):
    with pytest.raises(ConfigError, match="only for PLOC executions"):
        build(scene("builtin:teaching"), Config(), impl=impl, record=True)


@pytest.mark.parametrize("leaves", ["1", "adaptive", "4"])
@pytest.mark.parametrize("impl", ["lbvh", "sweep", "exact"])
@pytest.mark.parametrize("spec", BUILTINS)
def test_valid_on_builtin_scenes(spec, impl, leaves):
    result = cached_build(spec, impl, 14, "robust", leaves, record=False)
    assert_valid(result, scene(spec), f"{impl} on {spec} leaves={leaves}")
    if leaves == "1":
        assert result.bvh.node_count == 2 * len(scene(spec)) - 1


@pytest.mark.parametrize("impl", ["lbvh", "sweep"])
@pytest.mark.parametrize("spec", [pytest.param(s, marks=pytest.mark.xdist_group(s)) for s in SHARED])
def test_valid_on_shared_scenes(spec, impl):
    result = cached_build(spec, impl, 14, "robust", "adaptive", record=False)
    assert_valid(result, scene(spec), f"{impl} on {spec}")


@pytest.mark.xdist_group("shared:teapot")
def test_exact_valid_on_teapot():
    result = cached_build("shared:teapot", "exact", 14, "robust", "adaptive", record=False)
    assert_valid(result, scene("shared:teapot"), "exact on teapot")


def test_exact_refuses_large_scenes():
    from ploc.reference.tools.baselines.exact import MAX_PRIMITIVES

    with pytest.raises(ConfigError, match="O\\(n\\^2\\)"):
        build_exact(random_boxes(0, MAX_PRIMITIVES + 1), Config())


@pytest.mark.parametrize("n", [1, 2, 3])
@pytest.mark.parametrize("impl", ["lbvh", "sweep", "exact"])
def test_tiny_scenes(impl, n):
    boxes = random_boxes(n, n)
    result = build(boxes, Config(leaves="adaptive"), impl=impl)
    assert result.bvh.primitive_count == n
    assert_valid(result, type("S", (), {"boxes": boxes})(), f"{impl} n={n}")


# LBVH: the radix tree of Karras' Algorithm 4 against a recursive split of the sorted keys.

def radix_split_oracle(codes: np.ndarray) -> tuple[list, list, int]:
    """Top-down: a range splits after the last position sharing more than the range's common
    prefix with its first key (keys are (code, position), distinct)."""
    n = len(codes)
    left, right, leaf = {}, {}, {}
    ids = iter(range(10**9))

    def make(a, b):
        node = next(ids)
        if a == b:
            leaf[node] = a
            return node
        prefix = int(common_prefix(codes, np.array([a]), np.array([b]))[0])
        split = a
        while int(common_prefix(codes, np.array([a]), np.array([split + 1]))[0]) > prefix:
            split += 1
        left[node], right[node] = make(a, split), make(split + 1, b)
        return node

    root = make(0, n - 1)
    m = 2 * n - 1
    l_arr, r_arr, p_arr = np.full(m, -1), np.full(m, -1), np.full(m, -1)
    for v in left:
        l_arr[v], r_arr[v] = left[v], right[v]
    for v, pos in leaf.items():
        p_arr[v] = pos
    return l_arr, r_arr, p_arr, root


@pytest.mark.parametrize("case", range(8))
def test_lbvh_matches_the_recursive_radix_split(case):
    n = 2 + 7 * case
    boxes = random_boxes(case, n, grid=case % 2 == 1)  # odd cases: many equal codes
    s = frame_scale(frame_exponent(boxes))
    _, codes = morton_codes(boxes[:, 0] * s, boxes[:, 1] * s, Config(morton_bits=30))
    order = np.lexsort((np.arange(n), codes))
    left, right, pos, root = radix_split_oracle(codes[order])
    expected = canonical_binary(left, right, np.where(pos >= 0, order[np.maximum(pos, 0)], -1), root, boxes)
    assert build_lbvh(boxes, Config()).bvh.digest() == expected.digest()


# Sweep SAH against a plain recursive full sweep.

def sweep_oracle(boxes: np.ndarray) -> tuple:
    s = frame_scale(frame_exponent(boxes))
    lo, hi = boxes[:, 0] * s, boxes[:, 1] * s
    c = centroid(lo, hi)
    left, right, leaf = {}, {}, {}
    counter = [0]

    def area(items):
        a, b = lo[items].min(axis=0).astype(np.float64), hi[items].max(axis=0).astype(np.float64)
        d = b - a
        return 2.0 * ((d[0] * d[1] + d[1] * d[2]) + d[2] * d[0])

    def make(items):
        node = counter[0]
        counter[0] += 1
        if len(items) == 1:
            leaf[node] = items[0]
            return node
        best = None
        for axis in range(3):
            order = sorted(items, key=lambda p: (c[p, axis], p))
            for k in range(1, len(order)):
                cost = area(order[:k]) * k + area(order[k:]) * (len(order) - k)
                key = (cost, axis, abs(2 * k - len(order)), k)
                if best is None or key < best[0]:
                    best = (key, order[:k], order[k:])
        left[node], right[node] = make(best[1]), make(best[2])
        return node

    root = make(list(range(len(boxes))))
    m = 2 * len(boxes) - 1
    l_arr, r_arr, p_arr = np.full(m, -1), np.full(m, -1), np.full(m, -1)
    for v in left:
        l_arr[v], r_arr[v] = left[v], right[v]
    for v, p in leaf.items():
        p_arr[v] = p
    return canonical_binary(l_arr, r_arr, p_arr, root, boxes)


@pytest.mark.parametrize("case", range(8))
def test_sweep_matches_the_recursive_full_sweep(case):
    boxes = random_boxes(100 + case, 3 + 3 * case, grid=case % 2 == 1)
    assert build_sweep(boxes, Config()).bvh.digest() == sweep_oracle(boxes).digest()


# Exact agglomerative clustering against the O(n^3) brute force.

def exact_brute_force(boxes: np.ndarray):
    """Merge the pair with the smallest (SA of the union, smaller min primitive, larger min
    primitive), recomputing every pair each time: O(n^3), plain loops and float32 scalars."""
    s = frame_scale(frame_exponent(boxes))
    clusters = [(tuple(F32(v) * s for v in (*b[0], *b[1])), i, i) for i, b in enumerate(boxes)]  # (box, mp, node)
    n = len(boxes)
    left, right = np.full(2 * n - 1, -1), np.full(2 * n - 1, -1)
    next_node = n
    while len(clusters) > 1:
        best = None
        for a in range(len(clusters)):
            for b in range(a + 1, len(clusters)):
                (ba, ma, _), (bb, mb, _) = clusters[a], clusters[b]
                u = tuple(min(ba[k], bb[k]) for k in range(3)) + tuple(max(ba[k], bb[k]) for k in range(3, 6))
                key = (surface_area_xyz(*u), min(ma, mb), max(ma, mb))
                if best is None or key < best[0]:
                    best = (key, a, b, u)
        _, a, b, u = best
        (_, ma, na), (_, mb, nb) = clusters[a], clusters[b]
        left[next_node], right[next_node] = (na, nb) if ma < mb else (nb, na)
        merged = (u, min(ma, mb), next_node)
        clusters = [c for k, c in enumerate(clusters) if k not in (a, b)] + [merged]
        next_node += 1
    leaf = np.concatenate([np.arange(n), np.full(n - 1, -1)])
    return canonical_binary(left, right, leaf, next_node - 1, boxes)


@pytest.mark.parametrize("case", range(10))
def test_exact_matches_brute_force(case):
    boxes = random_boxes(200 + case, 2 + 3 * case, grid=case % 3 == 2)  # every third: heavy ties
    assert build_exact(boxes, Config()).bvh.digest() == exact_brute_force(boxes).digest()


def test_exact_matches_brute_force_on_copies():
    boxes = scene("builtin:copies").boxes[:24]
    assert build_exact(boxes, Config()).bvh.digest() == exact_brute_force(boxes).digest()


# Walter et al.'s lemma: PLOC with a window over every cluster builds the greedy hierarchy.

def clusters_as_sets(bvh) -> set[frozenset]:
    sets = {}
    for v in reversed(range(bvh.node_count)):
        if bvh.left[v] < 0:
            sets[v] = frozenset(bvh.prims[bvh.first[v]:bvh.first[v] + bvh.count[v]].tolist())
        else:
            sets[v] = sets[bvh.left[v]] | sets[bvh.right[v]]
    return set(sets.values())


PLOC_EXECUTIONS = [pytest.param(name, marks=[pytest.mark.gpu] if executions.get(name).needs_gpu else [])
                   for name in executions.names()]


@pytest.mark.parametrize("impl", PLOC_EXECUTIONS)
@pytest.mark.parametrize("case", range(8))
def test_full_window_ploc_equals_exact_clustering(case, impl):
    if executions.get(impl).unavailable():
        pytest.skip(f"{impl} unavailable: {executions.get(impl).unavailable()}")
    n = 3 + 8 * case
    boxes = random_boxes(300 + case, n)
    exact = build_exact(boxes, Config())
    assert exact.extra["distance_ties"] == 0, "the lemma needs a tie-free scene; pick another seed"
    ploc = build(boxes, Config(radius=n - 1), impl=impl)
    assert clusters_as_sets(ploc.bvh) == clusters_as_sets(exact.bvh)


def test_narrow_window_is_only_an_approximation():
    """The lemma's converse: with r = 1 the window misses neighbours and the hierarchy differs."""
    boxes = random_boxes(7, 60)
    assert clusters_as_sets(build(boxes, Config(radius=1), impl="vectorized").bvh) != \
        clusters_as_sets(build_exact(boxes, Config()).bvh)


def test_build_cli_runs_every_baseline(capsys):
    import json

    from ploc.reference.cli.main import main

    for impl in ("lbvh", "sweep", "exact"):
        assert main(["build", "builtin:city", "--impl", impl, "--leaves", "adaptive", "--json"]) == 0
        report = json.loads(capsys.readouterr().out)
        assert report["impl"] == impl and report["valid"]
        metrics = report["metrics"]
        assert metrics["embree_agreement"]["agree"] and metrics["ray_cost"]["node_visits"] > 1
        assert "skipped" in metrics["window_error"]
