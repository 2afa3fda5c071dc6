"""Small image checks for the pictures the views and tools draw: content, not headers.

A frame comparison in the style of manim's graphical tests (per-pixel difference, a tolerance for
anti-aliasing and font hinting), and content probes: how much of the picture is ink, and how many
pixels carry a named colour of the views' palette (ploc.viz.style), so a blank or one-colour image,
or a view that lost what it is there to show, fails.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image

MEAN_TOLERANCE = 1.5       # mean of the per-pixel max channel difference, 0..255
OUTLIER_LEVEL = 60         # a pixel differing by more than this on some channel ...
OUTLIER_TOLERANCE = 0.005  # ... may make up at most this fraction of the image


def load_rgb(path: Path) -> np.ndarray:
    with Image.open(path) as im:
        assert im.format == "PNG", f"{path}: {im.format}, not a PNG"
        return np.asarray(im.convert("RGB")).astype(np.int16)


def frame_difference(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """(mean difference, fraction of outlier pixels) of two same-size RGB frames."""
    assert a.shape == b.shape, f"size changed: {a.shape} vs {b.shape}"
    diff = np.abs(a - b).max(axis=2)
    return float(diff.mean()), float((diff > OUTLIER_LEVEL).mean())


def same_frame(a: np.ndarray, b: np.ndarray) -> bool:
    mean, outliers = frame_difference(a, b)
    return mean < MEAN_TOLERANCE and outliers < OUTLIER_TOLERANCE


def ink(image: np.ndarray, background=(255, 255, 255)) -> float:
    """Fraction of pixels that differ visibly from the background."""
    return float((np.abs(image - np.array(background)).max(axis=2) > 30).mean())


def colour_pixels(image: np.ndarray, colour: str, tolerance: int = 12) -> int:
    """Pixels within `tolerance` (per channel) of the '#rrggbb' colour."""
    rgb = np.array([int(colour[i:i + 2], 16) for i in (1, 3, 5)])
    return int((np.abs(image - rgb).max(axis=2) <= tolerance).sum())


def distinct_colours(image: np.ndarray) -> int:
    return len(np.unique(image.reshape(-1, 3), axis=0))
