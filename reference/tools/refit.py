"""Animated scenes: refit the previous frame's tree instead of rebuilding it, while it stays good.

Frames of an animation hold the same primitives, moved. Refitting keeps the previous tree's
topology (children, leaf ranges, primitive order) and recomputes every node box bottom-up: a
leaf's box is the exact union of its primitives' boxes, an interior node's the exact union of its
children's, in input coordinates (min and max only, so exact and conservative, like a build's
boxes; the validator accepts the result). This is the standard refit of dynamic-scene BVHs
(e.g. Wald et al. 2007, Kopta et al. 2012), not part of the PLOC paper. The refitted tree's SAH
cost grows as primitives drift from the clusters they were merged in; a frame is refitted when
that cost is below (1 + threshold) times the cost right after the last rebuild, and rebuilt
otherwise. `ploc build` says which it did per frame.

Frames come from a folder of .npy files (sorted by name), one .npy of shape (F, N, 3, 3) or
(F, N, 2, 3), or a procedural deformation of any scene (`deform`: wave, twist, explode).
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from ploc.reference.spec.bvh import Bvh, sah_cost
from ploc.reference.spec.errors import SceneError

DEFAULT_THRESHOLD = 0.05  # chosen from `ploc stress --bench refit` (docs/benchmarks-stress.md)


def interior_levels(bvh: Bvh) -> list[np.ndarray]:
    """Interior nodes level by level from the root, one breadth-first numpy step per level.

    Refitting walks them deepest level first, so children are done before parents; the levels
    depend only on the topology, so an animation computes them once per rebuild."""
    levels, frontier = [], np.array([0])
    while frontier.size:
        inner = frontier[bvh.left[frontier] >= 0]
        if inner.size:
            levels.append(inner)
        frontier = np.concatenate([bvh.left[inner], bvh.right[inner]])
    return levels


def refit(bvh: Bvh, boxes: np.ndarray, levels: list[np.ndarray] | None = None) -> Bvh:
    """`bvh`'s topology with every node box recomputed from `boxes` (N, 2, 3), bottom-up."""
    if len(boxes) != bvh.primitive_count:
        raise SceneError(f"a frame has {len(boxes)} primitives, the tree {bvh.primitive_count}")
    lo, hi = np.empty_like(bvh.lo), np.empty_like(bvh.hi)
    leaves = np.flatnonzero(bvh.left < 0)
    leaves = leaves[np.argsort(bvh.first[leaves], kind="stable")]  # ranges tile prims in this order
    starts = bvh.first[leaves]
    lo[leaves] = np.minimum.reduceat(boxes[bvh.prims, 0], starts, axis=0)
    hi[leaves] = np.maximum.reduceat(boxes[bvh.prims, 1], starts, axis=0)
    for ids in reversed(levels if levels is not None else interior_levels(bvh)):  # children before parents
        left, right = bvh.left[ids], bvh.right[ids]
        lo[ids] = np.minimum(lo[left], lo[right])
        hi[ids] = np.maximum(hi[left], hi[right])
    return Bvh(lo=lo, hi=hi, left=bvh.left, right=bvh.right, first=bvh.first, count=bvh.count, prims=bvh.prims)


# ---------------------------------------------------------------------------------------------
# Frames


@dataclass
class Animation:
    name: str
    count: int
    make_frame: Callable[[int], np.ndarray]  # raw frame k (validated by `frame`)

    def __len__(self) -> int:
        return self.count

    def frame(self, k: int) -> np.ndarray:
        from ploc.reference.tools.scenes import check_primitives

        return check_primitives(self.make_frame(k), f"{self.name} frame {k}")


DEFORMATIONS = ("wave", "twist", "explode")


def deformed(primitives: np.ndarray, kind: str, frames: int, name: str = "scene") -> Animation:
    """A procedural animation of `primitives` over `frames` frames (frame 0 is the input).

    wave:    a travelling wave lifts vertices by up to 5% of the scene's extent (gentle motion);
    twist:   the scene turns about its vertical axis by up to 90 degrees at the top (growing shear);
    explode: every primitive moves away from the centre, up to half the extent (clusters split).
    """
    if kind not in DEFORMATIONS:
        raise SceneError(f"unknown deformation {kind!r}; choose one of {', '.join(DEFORMATIONS)}")
    if frames < 1:
        raise SceneError(f"an animation needs at least one frame, got {frames}")
    base = np.asarray(primitives, np.float64)
    boxes = base.shape[1] == 2
    if boxes:  # a box moves as its 8 corners do, then bounds them: lo and hi moved alone may cross
        base = np.stack([np.stack([base[:, (i >> a) & 1, a] for a in range(3)], axis=-1) for i in range(8)], axis=1)
    flat = base.reshape(-1, 3)
    lo, hi = flat.min(axis=0), flat.max(axis=0)
    centre, extent = (lo + hi) / 2, float(np.max(hi - lo)) or 1.0

    def make(k: int) -> np.ndarray:
        t = k / max(frames - 1, 1)
        p = base.copy()
        if kind == "wave":
            phase = 2 * math.pi * ((p[..., 0] - lo[0]) / extent * 2 + t)
            p[..., 1] += 0.05 * extent * math.sin(math.pi * t) * np.sin(phase)
        elif kind == "twist":
            height = (p[..., 1] - lo[1]) / extent
            angle = t * (math.pi / 2) * height
            x, z = p[..., 0] - centre[0], p[..., 2] - centre[2]
            p[..., 0] = centre[0] + x * np.cos(angle) - z * np.sin(angle)
            p[..., 2] = centre[2] + x * np.sin(angle) + z * np.cos(angle)
        else:
            middle = p.mean(axis=1, keepdims=True) - centre
            p += 0.5 * t * middle / (np.linalg.norm(middle, axis=-1, keepdims=True) + 1e-12) * extent
        if boxes:
            p = np.stack([p.min(axis=1), p.max(axis=1)], axis=1)
        return p.astype(np.float32)

    return Animation(f"{name} ({kind}, {frames} frames)", frames, make)


def is_animation_file(spec) -> bool:
    """A folder, or a .npy whose header holds four dimensions."""
    path = Path(os.fspath(spec))
    if path.is_dir():
        return True
    if path.suffix.lower() != ".npy" or not path.is_file():
        return False
    from ploc.reference.tools.scenes.npy import is_frames_file

    return is_frames_file(path)


def load_animation(spec) -> Animation:
    """Frames from a folder of .npy files or one (F, N, 3|2, 3) .npy; SceneError names the problem."""
    from ploc.reference.tools.scenes.files import read_scene_file

    path = Path(os.fspath(spec))
    if path.is_dir():
        files = sorted(path.glob("*.npy"))
        if not files:
            raise SceneError(f"{path}: an animation folder needs .npy frames, found none")
        shape = read_scene_file(files[0]).shape

        def make(k: int) -> np.ndarray:
            frame = read_scene_file(files[k])
            if frame.shape != shape:
                raise SceneError(f"{files[k]}: shape {frame.shape}, but frame 0 has {shape}")
            return frame
        return Animation(str(path), len(files), make)
    from ploc.reference.io.files import regular_input
    from ploc.reference.tools.scenes.npy import read_frames

    frames = read_frames(regular_input(path, SceneError, "animation file"), str(path))
    return Animation(str(path), frames.shape[0], lambda k: np.array(frames[k]))


# ---------------------------------------------------------------------------------------------
# Building an animation


@dataclass
class FrameResult:
    frame: int
    action: str              # "build" or "refit"
    bvh: Bvh
    sah_cost: float
    growth: float            # SAH cost / the cost right after the last rebuild
    seconds: float           # the build, or the refit plus its SAH evaluation (and a rebuild if it failed)
    valid: bool | None = None  # the validator's verdict on this frame, when asked for
    refit_growth: float | None = None  # a rebuilt frame's rejected refit: its cost / the last rebuild's

    def to_json(self) -> dict:
        return {"frame": self.frame, "action": self.action, "sah_cost": self.sah_cost, "growth": self.growth,
                "refit_growth": self.refit_growth, "seconds": self.seconds, "digest": self.bvh.digest(),
                "valid": self.valid}


def build_animation(animation: Animation, config=None, impl: str = "auto", threshold: float = DEFAULT_THRESHOLD,
                    auto=(), on_frame=None, check: bool = False) -> list[FrameResult]:
    """Build frame 0, then refit each next frame while the cost stays within the threshold;
    `check` validates every frame's tree (outside the timed part)."""
    from ploc.reference.tools.build import build, primitive_boxes
    from ploc.reference.spec.config import Config
    from ploc.reference.spec.validate import validate

    config = config or Config()
    if not threshold >= 0:
        raise SceneError(f"the refit threshold must be >= 0, got {threshold}")
    results: list[FrameResult] = []
    tree, base_cost, levels = None, None, None
    for k in range(len(animation)):
        primitives = animation.frame(k)
        boxes = primitive_boxes(primitives)
        spent, tried = 0.0, None
        if tree is not None:
            start = time.perf_counter()
            candidate = refit(tree, boxes, levels)
            cost = sah_cost(candidate, config.c_t, config.c_i)
            spent = time.perf_counter() - start
            tried = _ratio(cost, base_cost)
            if cost <= base_cost * (1 + threshold):
                tree = candidate
                results.append(FrameResult(k, "refit", candidate, cost, _ratio(cost, base_cost), spent))
        if not results or results[-1].frame != k:
            built = build(primitives, config, impl=impl, auto=auto)
            tree, base_cost = built.bvh, built.sah_cost()
            levels = interior_levels(tree)
            results.append(FrameResult(k, "build", tree, base_cost, 1.0, spent + built.build_seconds, refit_growth=tried))
        if check:
            results[-1].valid = validate(tree, boxes).valid
        if on_frame:
            on_frame(results[-1])
    return results


def _ratio(cost: float, base: float) -> float:
    return cost / base if base > 0 else (1.0 if cost == 0 else math.inf)
