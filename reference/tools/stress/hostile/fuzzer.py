"""The loader fuzzer: byte-level mutations of the seed files (tests/stress/test_fuzz.py draws the
edits with hypothesis, `ploc stress --fuzz` with a seeded generator); a mutant must load and build a
valid tree, or give a SceneError, within the time budget."""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from ploc.reference.tools.stress.hostile.encoders import SEEDS
from ploc.reference.tools.stress.hostile.harness import LOAD_BUDGET_SECONDS

# ---------------------------------------------------------------------------------------------
# Mutations for fuzzing: (operation, position in [0, 1), payload) edits applied in order


EDIT_OPERATIONS = ("flip", "delete", "insert", "repeat", "truncate")


def apply_edits(data: bytes, edits: list[tuple[str, float, bytes]]) -> bytes:
    """Apply byte-level edits: flip one byte, delete or insert a run, repeat a slice, truncate."""
    out = bytearray(data)
    for operation, where, payload in edits:
        i = min(int(where * len(out)), max(len(out) - 1, 0))
        if operation == "flip" and out:
            out[i] ^= payload[0] if payload else 0xFF
        elif operation == "delete":
            del out[i:i + max(len(payload), 1)]
        elif operation == "insert":
            out[i:i] = payload
        elif operation == "repeat":
            out[i:i] = bytes(out[i:i + 1 + len(payload) * 4]) * 3
        elif operation == "truncate":
            del out[i:]
    return bytes(out)


def fuzz_outcome(name: str, data: bytes, folder: Path) -> tuple[bool, str | None]:
    """(loaded, problem): problem is None when a mutant of seed `name` either loads and builds a
    valid tree or gives a SceneError; otherwise it says what went wrong."""
    from ploc.reference.tools.build import build
    from ploc.reference.spec.errors import SceneError
    from ploc.reference.tools.scenes import load_scene
    from ploc.reference.spec.validate import validate

    path = folder / f"mutant{Path(name).suffix}"
    path.write_bytes(data)
    start = time.perf_counter()
    try:
        scene = load_scene(str(path))
    except SceneError:
        scene = None
    except Exception as error:
        return False, f"{name} mutant crashed the loader: {type(error).__name__}: {error}"
    if time.perf_counter() - start > LOAD_BUDGET_SECONDS:
        return scene is not None, f"{name} mutant took {time.perf_counter() - start:.1f} s to load"
    if scene is not None:
        result = build(scene, impl="vectorized")
        verdict = validate(result.bvh, scene.boxes)
        if not verdict.valid:
            return True, f"{name} mutant loaded but built an invalid tree: {verdict}"
    return scene is not None, None


def fuzz(seconds: float, seed: int = 0) -> dict:
    """Mutate the seed files for `seconds`; returns counts and the distinct problems found."""
    rng = np.random.default_rng(seed)
    names = sorted(SEEDS)
    seeds = {name: SEEDS[name]() for name in names}
    counts = {"mutants": 0, "loaded": 0, "problems": [], "seconds": seconds, "seed": seed}
    deadline = time.perf_counter() + seconds
    with tempfile.TemporaryDirectory(prefix="ploc-fuzz-") as tmp:
        while time.perf_counter() < deadline:
            name = names[rng.integers(len(names))]
            edits = [(EDIT_OPERATIONS[rng.integers(len(EDIT_OPERATIONS) - 1 if rng.random() < 0.9 else len(EDIT_OPERATIONS))],
                      float(rng.random()), bytes(rng.integers(0, 256, rng.integers(1, 9), np.uint8)))
                     for _ in range(rng.integers(1, 5))]
            loaded, problem = fuzz_outcome(name, apply_edits(seeds[name], edits), Path(tmp))
            counts["mutants"] += 1
            counts["loaded"] += loaded
            if problem and problem not in counts["problems"]:
                counts["problems"].append(problem)
    return counts
