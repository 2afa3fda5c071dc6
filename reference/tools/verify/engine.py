"""verify(): the four levels in order, each stopping at its first broken rule.

Level 1 (the BVH), 2 (agglomerative), 3 (PLOC under the declared choices), then 4 (the
specification). A level runs only when every level below it held; level 4 runs for a trace that
claims only level 3 too, so that the report names the first place its choices differ from the
specification's (not a broken rule: the exit status stays 0).
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from ploc.reference.tools.verify.choices import declared_choices, spec_choices, spec_config
from ploc.reference.tools.verify.data import TraceData
from ploc.reference.tools.verify.formulas import exponent_of
from ploc.reference.tools.verify.level1 import check_level1
from ploc.reference.tools.verify.level2 import check_level2
from ploc.reference.tools.verify.level3 import check_level3, check_sort, frame_factor
from ploc.reference.tools.verify.level4 import check_level4
from ploc.reference.tools.verify.report import Report, Violation

# Passes over the iteration entries, for a progress bar: level 2, level 3, level 4's search.
PASSES = 3


def input_boxes(t: TraceData, scene_boxes: np.ndarray | None) -> tuple[np.ndarray | None, str]:
    """The primitives' boxes (N, 2, 3) in input order, and where they came from."""
    if scene_boxes is not None:
        return np.asarray(scene_boxes, np.float32), "the scene"
    if t.has("scene/triangles"):
        tri = t["scene/triangles"]
        return np.stack([tri.min(axis=1), tri.max(axis=1)], axis=1).astype(np.float32), "the trace's scene/triangles"
    if t.has("nodes/lo", "nodes/hi", "sort/order"):
        n = t.n
        boxes = np.empty((n, 2, 3), np.float32)
        order = t["sort/order"].astype(np.int64)
        boxes[order, 0], boxes[order, 1] = t["nodes/lo"][n - 1:], t["nodes/hi"][n - 1:]
        return boxes, "the trace's leaf boxes"
    return None, "nothing"


def verify(t: TraceData, scene_boxes: np.ndarray | None = None, progress: Callable[[int], None] | None = None,
           fresh: Callable[[], object] | None = None, no_fresh: str = "no scene given") -> Report:
    """Check `t` level by level; `fresh`, given the scene, returns the first divergence from a
    fresh reference run (or None) for the last rule of level 4 (`no_fresh` says why there is none)."""
    choices, spec = declared_choices(t.meta), spec_choices(t.meta)
    differences = choices.differences_from(spec)
    claimed = 3 if differences else 4
    report = Report(t.source, t.execution, t.n, t.iterations, claimed, choices.to_json())
    boxes, boxes_from = input_boxes(t, scene_boxes)
    if boxes is not None and len(boxes) != t.n:
        raise ValueError(f"the scene has {len(boxes)} primitives, the trace {t.n}")
    if boxes_from == "the trace's leaf boxes":
        report.notes.append("no scene given and no scene/triangles: boxes are the trace's own leaves, so level 1 cannot "
                            "catch a wrong leaf box and level 4 cannot check the frame against the input")
    if choices.ties == "unspecified":
        report.notes.append("tie rule unspecified: any choice among equal distances is accepted")
    if differences:
        report.notes.append("claims level 3: its declared choices differ from the specification's: " + "; ".join(differences))
    leaf_lo = leaf_hi = None
    if boxes is not None and t.has("sort/order"):
        order = t["sort/order"].astype(np.int64)
        leaf_lo, leaf_hi = boxes[order, 0], boxes[order, 1]
    config = spec_config(t.meta)
    steps = [
        (1, lambda r: check_level1(t, boxes, boxes_from, r)),
        (2, lambda r: check_level2(t, boxes, boxes_from, choices.leaves, r, progress)),
        (3, lambda r: _level3(t, choices, boxes, leaf_lo, leaf_hi, r, progress)),
        (4, lambda r: _level4(t, config, spec, boxes if boxes_from != "the trace's leaf boxes" else None, leaf_lo, leaf_hi, r,
                              progress, fresh, no_fresh)),
    ]
    for level, run in steps:
        result = report.levels[level]
        result.status = "pass"
        try:
            run(result)
        except Violation as v:
            result.status, result.violation = "fail", v
            break
        if result.status == "pass" and result.unchecked:
            result.status = "partial"
    return report


def _level3(t, choices, boxes, leaf_lo, leaf_hi, result, progress) -> None:
    check_sort(t, choices, result)
    if choices.leaf_size is not None and t.has_bvh():
        count = t["bvh/count"]
        bad = (t["bvh/left"] < 0) & (count > choices.leaf_size)
        if bad.any():
            v = int(np.flatnonzero(bad)[0])
            raise Violation("collapse.leaf_size", f"leaf {v} holds {int(count[v])} primitives, the declared leaf size is "
                            f"{choices.leaf_size}", node=v, values={"count": int(count[v]), "leaves": choices.leaf_size},
                            array=f"bvh/count[{v}]")
    if choices.frame == "normalised" and boxes is None and not t.has("frame/exponent"):
        result.unchecked.append("the nearest-neighbour search (the normalised frame needs frame/exponent or the scene)")
        return
    factor = frame_factor(t, boxes, choices, exponent_of)
    check_level3(t, choices, leaf_lo, leaf_hi, factor, result, progress)


def _level4(t, config, spec, boxes, leaf_lo, leaf_hi, result, progress, fresh, no_fresh) -> None:
    check_level4(t, config, spec, boxes, leaf_lo, leaf_hi, result, progress)
    if fresh is None:
        result.unchecked.append(f"the comparison with a fresh reference run ({no_fresh})")
        return
    divergence = fresh()
    if divergence is not None:
        raise Violation("reference.identical", f"{divergence}", iteration=getattr(divergence, "iteration", None),
                        slot=getattr(divergence, "index", None) if getattr(divergence, "what", "") == "cluster" else None,
                        values={"field": getattr(divergence, "field", None), "trace": _plain(getattr(divergence, "a", None)),
                                "reference": _plain(getattr(divergence, "b", None))},
                        array=getattr(divergence, "location", None) or None)


def _plain(v):
    return v.tolist() if hasattr(v, "tolist") else v
