"""Two small image snapshots of the views, compared with a tolerance (manim-style frame tests).

They catch a view that silently changes its look (colours, layout, a lost legend). The PNGs live
in tests/snapshots/ (about 20 KB each). After an intended change, regenerate them with

    PLOC_UPDATE_SNAPSHOTS=1 .venv/bin/python -m pytest tests/test_viz_snapshots.py -n 0

and look at them before committing.
"""

from __future__ import annotations

import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from PIL import Image  # noqa: E402

from conftest import cached_build  # noqa: E402
from ploc.viz.steps import Step  # noqa: E402
from ploc.viz.views import save_step  # noqa: E402

SNAPSHOTS = Path(__file__).with_name("snapshots")
UPDATE = os.environ.get("PLOC_UPDATE_SNAPSHOTS") == "1"
CASES = {
    "teaching-merge-2": (Step("mutual_merges", 2), ("scene", "arrows", "merges")),
    "teaching-compaction-2": (Step("compaction", 2), ("compaction",)),
    "teaching-window-1": (Step("nearest_neighbours", 1), ("window",)),
}


def load_rgb(path: Path) -> np.ndarray:
    with Image.open(path) as im:
        return np.asarray(im.convert("RGB")).astype(np.int16)


@pytest.mark.parametrize("name", sorted(CASES))
def test_view_matches_its_snapshot(name, tmp_path):
    step, views = CASES[name]
    trace = cached_build("builtin:teaching", "vectorized", 14, "robust", "adaptive").trace
    fresh = tmp_path / f"{name}.png"
    save_step(trace, step, fresh, views, dpi=45)
    stored = SNAPSHOTS / f"{name}.png"
    if UPDATE:
        SNAPSHOTS.mkdir(exist_ok=True)
        with Image.open(fresh) as im:
            im.save(stored, optimize=True)
        # Never the image just written against itself: a second, separate render is compared.
        fresh = tmp_path / f"{name}-again.png"
        save_step(trace, step, fresh, views, dpi=45)
    assert stored.exists(), f"missing snapshot {stored}: regenerate with PLOC_UPDATE_SNAPSHOTS=1"
    assert stored.stat().st_size < 50_000
    a, b = load_rgb(fresh), load_rgb(stored)
    assert a.shape == b.shape, f"size changed: {a.shape} vs {b.shape} (fresh image: {fresh})"
    diff = np.abs(a - b).max(axis=2)
    assert diff.mean() < 1.5 and (diff > 60).mean() < 0.005, (
        f"{name} differs from its snapshot (mean {diff.mean():.2f}, {100 * (diff > 60).mean():.2f}% of pixels); "
        f"fresh image: {fresh}")


# What each snapshot must show, whatever its pixels: the palette colour of the view's subject
# (ploc.viz.style) on at least this many pixels, so a blank or stripped image cannot be stored.
SUBJECT = {"teaching-merge-2": ("PARTNER", 100), "teaching-compaction-2": ("KEPT", 300),
           "teaching-window-1": ("WINDOW", 300)}


@pytest.mark.parametrize("name", sorted(CASES))
def test_snapshot_shows_its_subject(name):
    from ploc.viz import style
    from tests.oracles.pictures import colour_pixels, distinct_colours, ink

    image = load_rgb(SNAPSHOTS / f"{name}.png")
    colour, least = SUBJECT[name]
    assert ink(image) > 0.05 and distinct_colours(image) > 50, f"{name}: a nearly blank picture"
    assert colour_pixels(image, getattr(style, colour)) >= least, f"{name}: too few {colour} pixels"


def test_the_tolerance_sees_one_iteration_of_change(tmp_path):
    """The comparison can fail: the same view one iteration later is not within the tolerance."""
    from tests.oracles.pictures import frame_difference, same_frame

    step, views = CASES["teaching-merge-2"]
    trace = cached_build("builtin:teaching", "vectorized", 14, "robust", "adaptive").trace
    later = tmp_path / "later.png"
    save_step(trace, type(step)(step.name, step.iteration + 1), later, views, dpi=45)
    stored = load_rgb(SNAPSHOTS / "teaching-merge-2.png")
    assert not same_frame(load_rgb(later), stored), frame_difference(load_rgb(later), stored)
