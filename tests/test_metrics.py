"""Quality metrics (reference/tools/metrics/) and the Embree anchor (reference/tools/embree.py).

Oracles: a brute-force closest hit (every ray against every triangle) for the traversal, a
closed mesh for watertightness, plain loops for the Morton-window error, and Embree's robust
hits for every builder's tree on every shared scene (a seeded subset of the bench rays).
"""

from __future__ import annotations

import numpy as np
import pytest

from ploc.reference import Bvh, Config, ConfigError
from ploc.reference import build
from ploc.reference.tools import embree
from ploc.reference.spec.bvh import sah_cost
from ploc.reference.spec.geometry import frame_scale, surface_area_xyz
from ploc.reference.tools.metrics.agreement import agreement
from ploc.reference.tools.metrics.rays import camera_rays, ray_set, scene_box
from ploc.reference.tools.metrics.sah import PAPER, parse_constants, sah_report
from ploc.reference.tools.metrics.traversal import backend, ray_cost, trace_rays
from ploc.reference.tools.metrics.triangle import intersect, shear
from ploc.reference.tools.metrics.window import window_error
from ploc.reference.spec.validate import validate
from tests.conftest import cached_build, scene

SHARED = ["shared:teapot", "shared:bunny", "shared:sponza_dabrovic", "shared:dream_apartment",
          "shared:dragon_res2", "shared:igea"]


def brute_force_hits(triangles, origins, directions, chunk=400_000):
    """Every ray against every triangle with the same watertight test: the closest t, and the
    lowest-index primitive at that t."""
    r, n = len(origins), len(triangles)
    t_best = np.full(r, np.inf, np.float32)
    prim = np.full(r, -1, np.int32)
    axes, s = shear(directions)
    step = max(1, chunk // n)
    for a in range(0, r, step):
        rays = np.arange(a, min(r, a + step))
        pr, pp = np.repeat(rays, n), np.tile(np.arange(n), len(rays))
        t = intersect(triangles[pp], origins[pr], axes[pr], s[pr]).reshape(len(rays), n)
        best = t.min(axis=1)
        t_best[rays] = best
        prim[rays] = np.where(np.isfinite(best), np.argmin(t, axis=1), -1)
    return {"t": t_best, "prim": prim}


# SAH with selectable constants.

def test_sah_constants_are_selectable():
    bvh = cached_build("builtin:city", "vectorized", 14, "robust", "adaptive", record=False).bvh
    assert sah_report(bvh)["cost"] == sah_cost(bvh, *PAPER)
    assert sah_report(bvh, (1.0, 1.0))["cost"] != sah_report(bvh)["cost"]
    assert parse_constants("1,1.5") == (1.0, 1.5)
    for bad in ("3", "a,b", "0,2", "-1,2"):
        with pytest.raises(ConfigError, match="SAH constants"):
            parse_constants(bad)


# The watertight ray/triangle test.

def test_triangle_hit_distance_and_misses():
    tri = np.array([[[0, 0, 5], [1, 0, 5], [0, 1, 5]]], np.float32)
    origins = np.array([[0.25, 0.25, 0], [2, 2, 0], [0.25, 0.25, 6]], np.float32)
    directions = np.array([[0, 0, 1], [0, 0, 1], [0, 0, 1]], np.float32)
    axes, s = shear(directions)
    t = intersect(np.repeat(tri, 3, axis=0), origins, axes, s)
    assert t[0] == np.float32(5.0) and np.isinf(t[1]) and np.isinf(t[2]), "hit, miss beside, miss behind"
    degenerate = np.array([[[0, 0, 5], [1, 1, 5], [2, 2, 5]]], np.float32)
    assert np.isinf(intersect(degenerate, origins[:1], axes[:1], s[:1])[0])


def test_shared_edges_and_vertices_never_leak():
    """Rays aimed at points of the diagonal shared by two triangles hit at least one of them,
    from many directions (the rounded direction may pass beside the point, never through a gap;
    the sphere test below covers vertices)."""
    quad = np.array([[[0, 0, 0], [1, 0, 0], [1, 1, 0]], [[0, 0, 0], [1, 1, 0], [0, 1, 0]]], np.float32)
    rng = np.random.default_rng(3)
    targets = np.array([[x, x, 0] for x in (0.125, 0.3, 0.5, 0.7, 0.875)], np.float32)
    origins = (targets[:, None, :] + rng.normal(size=(len(targets), 200, 3)).astype(np.float32)).reshape(-1, 3)
    origins[:, 2] = np.abs(origins[:, 2]) + 0.1
    directions = np.repeat(targets, 200, axis=0) - origins
    axes, s = shear(directions)
    t0 = intersect(np.repeat(quad[:1], len(origins), axis=0), origins, axes, s)
    t1 = intersect(np.repeat(quad[1:], len(origins), axis=0), origins, axes, s)
    assert np.all(np.isfinite(t0) | np.isfinite(t1))


def test_closed_mesh_is_watertight():
    """From inside a closed mesh every ray hits it: random directions, axis directions, and
    directions exactly at the vertices."""
    import trimesh

    sphere = trimesh.creation.icosphere(subdivisions=3)
    tris = sphere.triangles.astype(np.float32)
    rng = np.random.default_rng(5)
    dirs = np.concatenate([rng.normal(size=(3000, 3)), np.eye(3), -np.eye(3), sphere.vertices]).astype(np.float32)
    for centre in (np.zeros(3), np.array([0.1, -0.2, 0.05])):
        origins = np.broadcast_to(centre.astype(np.float32), dirs.shape)
        bvh = build(tris, Config(leaves="adaptive"), impl="vectorized").bvh
        hits = trace_rays(bvh, tris, origins, dirs)
        assert np.all(hits["prim"] >= 0), f"{np.count_nonzero(hits['prim'] < 0)} rays leaked out of the sphere"


# The traversal against the brute force, on trees of every kind and leaf size.

@pytest.mark.parametrize("impl,leaves", [("vectorized", "1"), ("vectorized", "adaptive"), ("vectorized", "4"),
                                         ("lbvh", "1"), ("sweep", "adaptive"), ("exact", "8")])
@pytest.mark.parametrize("spec", ["builtin:city", "builtin:airplane"])
def test_traversal_equals_brute_force(spec, impl, leaves):
    mesh = scene(spec)
    origins, directions = ray_set(mesh.primitives, "test")
    pick = np.random.default_rng(1).choice(len(origins), 600, replace=False)
    origins, directions = origins[pick], directions[pick]
    bvh = cached_build(spec, impl, 14, "robust", leaves, record=False).bvh
    ours = trace_rays(bvh, mesh.primitives, origins, directions)
    truth = brute_force_hits(mesh.primitives, origins, directions)
    assert np.array_equal(ours["t"], truth["t"]), "closest distances must be bit-identical (same test)"
    differ = np.flatnonzero(ours["prim"] != truth["prim"])
    if differ.size:  # a different primitive only at an equal distance
        axes, s = shear(directions[differ])
        t_ours = intersect(mesh.primitives[ours["prim"][differ]], origins[differ], axes, s)
        assert np.array_equal(t_ours, truth["t"][differ])
    assert np.count_nonzero(ours["prim"] >= 0) > 50
    assert np.all(ours["node_visits"][ours["prim"] >= 0] >= 1) and ours["node_visits"].max() < bvh.node_count


def test_t_max_and_counts_of_a_single_leaf():
    mesh = scene("builtin:ant")
    tris = mesh.primitives
    lo, hi = mesh.boxes[:, 0].min(axis=0), mesh.boxes[:, 1].max(axis=0)
    leaf = Bvh(lo=lo[None], hi=hi[None], left=[-1], right=[-1], first=[0], count=[len(tris)], prims=np.arange(len(tris)))
    assert validate(leaf, mesh.boxes)
    origins, directions = camera_rays(*scene_box(tris), width=8)
    hits = trace_rays(leaf, tris, origins, directions)
    hit = hits["prim"] >= 0
    assert hit.any() and np.all(hits["node_visits"][hit] == 1) and np.all(hits["prim_tests"][hit] == len(tris))
    cut = float(np.median(hits["t"][hit]))
    near = trace_rays(leaf, tris, origins, directions, t_max=cut)
    assert np.all(near["t"][near["prim"] >= 0] < cut) and np.count_nonzero(near["prim"] >= 0) < np.count_nonzero(hit)
    cost = ray_cost(hits)
    assert cost["rays"] == len(origins) and cost["hit_rays"] == int(hit.sum())


def test_ray_sets_are_fixed_and_seeded():
    tris = scene("builtin:city").primitives
    a, b = ray_set(tris, "test"), ray_set(tris, "test")
    assert all(np.array_equal(x, y) for x, y in zip(a, b))
    assert not np.array_equal(ray_set(tris, "test", seed=1)[1], a[1])
    assert len(a[0]) == 4 * 16 * 16 + 1024 and a[0].dtype == np.float32
    assert np.allclose(np.linalg.norm(a[1], axis=1), 1, atol=1e-6)
    lo, hi = scene_box(tris)
    to_centre = (lo + hi) / 2 - a[0][:1024]
    assert np.all(np.sum(to_centre * a[1][:1024], axis=1) > 0), "camera rays look at the scene"


# The Morton window's approximation error.

def window_error_by_loops(trace):
    """Every slot of every iteration, plain loops: windowed distance > the exact minimum."""
    s = frame_scale(int(trace.arrays["frame/exponent"][0]))
    errors = searches = 0
    for k in range(trace.iterations):
        it = trace.iteration(k)
        boxes = [tuple((trace.arrays["nodes/lo"][c] * s).tolist() + (trace.arrays["nodes/hi"][c] * s).tolist())
                 for c in it["clusters"]]
        for i, a in enumerate(boxes):
            best = min(surface_area_xyz(*[np.float32(v) for v in
                                          (min(a[0], b[0]), min(a[1], b[1]), min(a[2], b[2]),
                                           max(a[3], b[3]), max(a[4], b[4]), max(a[5], b[5]))])
                       for j, b in enumerate(boxes) if j != i)
            errors += it["distance"][i] > best
            searches += 1
    return errors / searches


@pytest.mark.parametrize("radius", [1, 3])
def test_window_error_equals_plain_loops(radius):
    trace = build(scene("builtin:ant").primitives[:150], Config(radius=radius), impl="vectorized", record=True).trace
    measured = window_error(trace, samples=10**6)  # every slot: no sampling
    assert measured["overall"] == pytest.approx(window_error_by_loops(trace), abs=1e-12)
    assert measured["overall"] > 0


def test_full_window_has_no_error_and_sampling_is_seeded():
    tris = scene("builtin:ant").primitives[:120]
    assert window_error(build(tris, Config(radius=119), impl="vectorized", record=True).trace)["overall"] == 0
    trace = cached_build("builtin:city", "vectorized", 4, "robust", "1").trace
    a, b = window_error(trace, samples=32, seed=3), window_error(trace, samples=32, seed=3)
    assert a == b and 0 < a["overall"] < 1 and a["iterations"][0]["sampled"] == 32


# The agreement check itself.

def test_agreement_catches_wrong_hits():
    mesh = scene("builtin:city")
    origins, directions = ray_set(mesh.primitives, "test")
    bvh = cached_build("builtin:city", "vectorized", 14, "robust", "adaptive", record=False).bvh
    ours = trace_rays(bvh, mesh.primitives, origins, directions)
    assert agreement(ours, ours, mesh.primitives, origins, directions)["agree"]
    hit = np.flatnonzero(ours["prim"] >= 0)
    far = dict(ours, t=ours["t"].copy())
    far["t"][hit[0]] *= np.float32(1.001)
    assert agreement(far, ours, mesh.primitives, origins, directions)["distance"] == 1
    lost = dict(ours, prim=ours["prim"].copy())
    lost["prim"][hit[1]] = -1
    assert agreement(lost, ours, mesh.primitives, origins, directions)["hit_miss"] == 1
    other = dict(ours, prim=ours["prim"].copy())
    other["prim"][hit[2]] = (ours["prim"][hit[2]] + len(mesh) // 2) % len(mesh)
    report = agreement(other, ours, mesh.primitives, origins, directions)
    assert not report["agree"] and report["primitive"] == 1 and report["first"][0]["ray"] == hit[2]


# Embree: the external anchor.

def test_embree_library_and_qualities():
    assert embree.unavailable() is None
    tris = scene("builtin:room").primitives
    for quality in ("low", "medium", "high"):
        assert embree.build_seconds(tris, quality) > 0
    for quality in ("low", "medium"):
        bvh = embree.embree_bvh(scene("builtin:room").boxes, quality)
        assert validate(bvh, scene("builtin:room").boxes)
        assert bvh.count[bvh.is_leaf].max() <= 8
    with pytest.raises(ValueError, match="high"):
        embree.embree_bvh(scene("builtin:room").boxes, "high")


def builders_of(spec):
    """Every builder's tree for the agreement test: PLOC (the reference; every other PLOC
    execution builds the same tree, bit for bit, which the equivalence tests check), the
    baselines, and Embree's own low and medium trees."""
    mesh = scene(spec)
    trees = {impl: cached_build(spec, impl, 14, "robust", "adaptive", record=False).bvh
             for impl in ("vectorized", "lbvh", "sweep")}
    if len(mesh) <= 7000:
        trees["exact"] = cached_build(spec, "exact", 14, "robust", "adaptive", record=False).bvh
    for quality in ("low", "medium"):
        trees[f"embree {quality}"] = embree.embree_bvh(mesh.boxes, quality)
    return trees


@pytest.mark.parametrize("spec", [pytest.param(s, marks=pytest.mark.xdist_group(s)) for s in SHARED])
def test_hits_agree_with_embree_for_every_builder(spec):
    mesh = scene(spec)
    origins, directions = ray_set(mesh.primitives, "test", seed=int.from_bytes(spec.encode(), "little") % 1000)
    theirs = embree.closest_hits(mesh.primitives, origins, directions)
    assert np.count_nonzero(theirs["prim"] >= 0) > len(origins) // 10
    traversals = [("numpy", trace_rays)] + ([backend()] if backend()[0] != "numpy" else [])
    for name, bvh in builders_of(spec).items():
        for traversal, trace in traversals:
            hits = trace(bvh, mesh.primitives, origins, directions)
            report = agreement(hits, theirs, mesh.primitives, origins, directions)
            assert report["agree"], f"{spec}, {name} tree, {traversal} traversal: {report}"


def test_a_scene_at_the_float32_limit_gets_no_ray_metrics_and_no_warning():
    """At +-3.4e38 the cameras' eyes and the float32 ray parameters overflow: the metrics say so
    instead of reporting a ray cost measured on overflowed rays (and numpy warns of nothing)."""
    import warnings

    from ploc.reference import build
    from ploc.reference.spec.scene import Scene
    from ploc.reference.tools.metrics.rays import unsuitable
    from ploc.reference.tools.metrics.summary import tree_metrics

    huge = np.array([[[-3.4e38, 0, 0], [3.4e38, 1, 0], [0, 3.4e38, 1]], [[0, 0, 0], [1, 0, 0], [0, 1, 0]]], np.float32)
    scene = Scene("huge", huge)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        metrics = tree_metrics(scene, build(scene, impl="vectorized"))
    assert "overflow" in metrics["ray_cost"]["skipped"] and "skipped" in metrics["embree_agreement"]
    assert unsuitable(huge[1:] * np.float32(1e6)) is None  # an ordinary large scene is measured
