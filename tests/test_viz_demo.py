"""`ploc demo` (what `make demo` runs) also writes an animation and a 3D picture, and says where."""

from __future__ import annotations

import re

import numpy as np
from PIL import Image

from ploc.reference.cli.main import main
from ploc.reference.spec.trace import Trace
from ploc.viz.animate import count_frames, frame_steps
from ploc.reference.io import load_trace


def test_demo_writes_the_animation_and_the_3d_picture(tmp_path, capsys):
    assert main(["demo", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    adaptive = load_trace(tmp_path / "city-adaptive.trace")
    assert adaptive.collapse() is not None
    frames = int(re.search(r"city-steps\.gif\s+\(animation: (\d+) steps", out).group(1))
    assert frames == count_frames(tmp_path / "city-steps.gif") == len(frame_steps(adaptive, 120, detail=2))
    assert "city-3d.png" in out and "ploc view" in out
    with Image.open(tmp_path / "city-3d.png") as im:
        rgb = np.asarray(im.convert("RGB")).astype(np.int16)
    assert (np.abs(rgb - 255).sum(axis=2) > 30).mean() > 0.05, "the 3D picture is not blank"
