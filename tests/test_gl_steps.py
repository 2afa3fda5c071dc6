"""The GL building blocks on their own: the radix sort and the prefix scan against numpy, the
step vocabulary of its shaders and timers, and the Config as uniforms.

The equivalence tests see the sort and the scan only through whole builds; here their edge cases
are direct: sizes around the tile and block boundaries, all-equal keys (stability), 63-bit keys
that differ only in the high word, and a scan long enough for the multi-chunk block-sum pass.
Then the names (ploc.reference.spec.steps): every timer key is a step, a fused pass or "total",
every step is timed and has a shader named by it, and every shader dispatched under a key does
that key's step. Last, the Config's uniforms: spelled as its fields, encoded as the C++ build
encodes them (gpu/cuda/include/ploc/config.h), every field accounted for.
"""

from __future__ import annotations

import dataclasses
import re
from collections import defaultdict
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest

from ploc.gpu.gl import iterations, programs, uniforms
from ploc.reference.cli.programs import gl_bench as bench
from ploc.gpu.gl.build import build_gl, device_for
from ploc.gpu.gl.context import get_context
from ploc.gpu.gl.device import Device
from ploc.gpu.gl.scan import Scan
from ploc.gpu.gl.sort import radix_sort
from ploc.gpu.gl.timing import StageTimer
from ploc.reference import Config, build
from ploc.reference.spec import steps
from ploc.reference.spec.config import TIE_RULES
from ploc.reference.spec.errors import ConfigError
from tests.conftest import scene

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def device():
    ctx = get_context()
    with ctx:
        d = device_for(ctx)
        yield d
        d.release()


def gpu_sort(device, codes: np.ndarray, morton_bits: int) -> np.ndarray:
    n = len(codes)
    state = device.buffer("state", 4 * 24)
    scan = Scan(device, max(256 * -(-n // 1024), 1), state)
    lo = device.buffer("lo", data=(codes & 0xFFFFFFFF).astype(np.uint32))
    hi = device.buffer("hi", data=(codes >> 32).astype(np.uint32))
    values = device.buffer("values", data=np.arange(n, dtype=np.uint32))
    out = radix_sort(device, scan, lo, hi, values, n, morton_bits)
    return device.read(out[2], np.int32, n)


@pytest.mark.parametrize("bits", [30, 63])
@pytest.mark.parametrize("n", [1, 255, 1024, 1025, 4097, 70_000])
def test_radix_sort_is_a_stable_sort_by_code(device, rng, n, bits):
    codes = rng.integers(0, 1 << bits, n, dtype=np.uint64)
    codes[rng.random(n) < 0.3] = codes[0]  # many duplicates: stability matters
    assert np.array_equal(gpu_sort(device, codes, bits), np.lexsort((np.arange(n), codes)))


def test_radix_sort_keeps_input_order_of_equal_keys(device):
    codes = np.full(3000, 12345, np.uint64)
    assert np.array_equal(gpu_sort(device, codes, 30), np.arange(3000))


def test_radix_sort_orders_by_the_high_word(device, rng):
    codes = (rng.integers(0, 1 << 31, 5000, dtype=np.uint64) << np.uint64(32)) | np.uint64(7)
    assert np.array_equal(gpu_sort(device, codes, 63), np.lexsort((np.arange(5000), codes)))


@pytest.mark.parametrize("n", [1, 1023, 1024, 1025, 300_000])
def test_exclusive_scan(device, rng, n):
    values = rng.integers(0, 5, (n, 2)).astype(np.uint32)
    state = device.buffer("state", 4 * 24)
    scan = Scan(device, n, state)
    src, dst = device.buffer("values", data=values), device.buffer("scanned", 8 * n)
    scan.exclusive(src, dst, n)
    expected = np.cumsum(values, axis=0, dtype=np.uint64) - values
    assert np.array_equal(device.read(dst, np.uint32, 2 * n).reshape(n, 2), expected.astype(np.uint32))
    assert device.read(state, np.uint32, 2, 4 * 13).tolist() == values.sum(axis=0).tolist()


# The step vocabulary -------------------------------------------------------------------------

class DispatchLog(StageTimer):
    """A stage timer that also notes which shader each dispatch ran, under the innermost stage."""

    def __init__(self, ctx) -> None:
        super().__init__(ctx)
        self.stack: list[str] = []
        self.shaders: dict[str, set[str]] = defaultdict(set)

    @contextmanager
    def __call__(self, stage: str):
        with super().__call__(stage):
            self.stack.append(stage)
            try:
                yield
            finally:
                self.stack.pop()


@pytest.fixture
def logged_build(monkeypatch):
    """A timed GL build of a scene that collapses, with the shader names seen under each key."""
    log = DispatchLog(get_context())
    for method in ("run", "run_indirect"):
        original = getattr(Device, method)

        def logged(self, program, *args, _original=original, **kwargs):
            log.shaders[log.stack[-1] if log.stack else "(no stage)"].add(program.ploc_name)
            return _original(self, program, *args, **kwargs)

        monkeypatch.setattr(Device, method, logged)
    boxes = scene("builtin:city").boxes
    config = Config(leaves="adaptive", morton_bits=63)
    out = build_gl(boxes, config, timer=log)
    assert out.bvh.digest() == build(boxes, config, impl="vectorized").digest, "timing changed the tree"
    return log, out


def step_of(shader: str) -> str | None:
    """The step a shader file is named by, or None for a helper (radix_*, scan_*)."""
    if shader.startswith(programs.HELPER_PREFIXES):
        return None
    matches = [s for s in steps.STEPS if shader.startswith(s)]
    assert matches, f"shader {shader} is named by no step of {steps.STEPS} and is no helper {programs.HELPER_PREFIXES}"
    return max(matches, key=len)


def test_every_timer_key_is_a_step_name(logged_build):
    log, out = logged_build
    for key in log.seconds:
        steps.check_pass_name(key)
    assert out.extra["stage_seconds"] == log.seconds
    fused = steps.fused("mutual_merges", "compaction")
    assert set(log.seconds) == {*steps.STEPS, fused, steps.TOTAL} - {"compaction"}, "every step is timed"
    issued = -(-out.iterations // iterations.READBACK_EVERY) * iterations.READBACK_EVERY  # whole rounds
    assert all(log.calls[k] == issued for k in ("nearest_neighbours", "mutual_merges", fused))


def test_every_dispatch_runs_the_step_of_its_timer_key(logged_build):
    log, _ = logged_build
    assert "(no stage)" not in log.shaders and steps.TOTAL not in log.shaders, "a dispatch outside every step"
    for key, shaders in log.shaders.items():
        for shader in shaders:
            step = step_of(shader)
            assert step is None or step in key.split(steps.FUSED), f"{shader} dispatched under {key!r}"
    for key in set(log.seconds) - {steps.TOTAL}:
        assert any(step_of(s) in key.split(steps.FUSED) for s in log.shaders[key]), f"no shader of {key!r} ran"


def test_every_step_has_a_shader_named_by_it():
    shaders = sorted(p.name for p in programs.SHADERS.glob("*.comp"))
    for shader in shaders:
        step_of(shader)  # named by a step, or a helper
    for step in steps.STEPS:
        assert any(step_of(s) == step for s in shaders), f"no shader named by the step {step!r}"


def test_a_stage_outside_the_vocabulary_is_refused():
    timer = StageTimer()
    with pytest.raises(ValueError, match="not a step name"):
        with timer("mutual merges (flags)"):
            pass
    with pytest.raises(ValueError, match="not consecutive"):
        with timer("sort+compaction"):
            pass


def test_bench_reports_the_step_names():
    report = bench.measure("builtin:teaching", Config(leaves="adaptive"), repeat=1)
    for key in report["stages_s"]:
        steps.check_pass_name(key)
    assert report["timed_total_s"] == report["stages_s"][steps.TOTAL]
    table = bench.markdown(report)
    assert "| nearest_neighbours |" in table and "| mutual_merges+compaction |" in table


# The Config as uniforms ----------------------------------------------------------------------

def declared_uniforms() -> dict[str, set[str]]:
    """uniform name -> the shaders declaring it."""
    out = defaultdict(set)
    for path in programs.SHADERS.glob("*.comp"):
        for name in re.findall(r"^uniform\s+\w+\s+(\w+)\s*;", programs.source(path.name), re.M):
            out[name].add(path.name)
    return out


def test_config_uniforms_are_spelled_as_the_config_fields():
    fields = [f.name for f in dataclasses.fields(Config)]
    declared = declared_uniforms()
    encoded = uniforms.config_uniforms(Config())
    accounted = [set(encoded), set(uniforms.HOST_SIDE), set(uniforms.REFUSED)]
    assert set().union(*accounted) == set(fields), "every Config field encoded, host-side or refused"
    assert sum(map(len, accounted)) == len(fields), "each field in one place"
    for name in encoded:
        assert declared.get(name), f"no shader declares the uniform {name!r}"
    for name in set(fields) - set(encoded):
        assert name not in declared, f"{sorted(declared[name])} declare {name!r}, which config_uniforms never sets"


@pytest.mark.parametrize("config, expected", [
    (Config(), dict(radius=14, ties=0, leaves=1, c_t=np.float32(3.0), c_i=np.float32(2.0))),
    (Config(radius=5, ties="paper", leaves="adaptive", c_t=0.1, c_i=1e-40),
     dict(radius=5, ties=1, leaves=0, c_t=np.float32(0.1), c_i=np.float32(1e-40))),
    (Config(leaves="7", morton_bits=63, morton_axes="nonflat"),
     dict(radius=14, ties=0, leaves=7, c_t=np.float32(3.0), c_i=np.float32(2.0))),
])
def test_config_uniform_values(config, expected):
    got = uniforms.config_uniforms(config)
    assert got == expected
    assert all(type(got[k]) is np.float32 for k in ("c_t", "c_i")), "float32, written as its own bytes"


def test_the_radius_uniform_follows_the_radius_schedule():
    config = Config(radius=6, radius_schedule="grow")
    assert [uniforms.config_uniforms(config, k)["radius"] for k in range(10)] == [config.radius_at(k)
                                                                                  for k in range(10)]
    assert [config.radius_at(k) for k in range(10)] != [6] * 10


def test_encodings_are_the_cpp_builds():
    """Enum values by their index in the spec's tuples and leaves 0 = adaptive, as config.h says."""
    header = (ROOT / "gpu/cuda/include/ploc/config_schema.h").read_text()
    ties = dict(re.findall(r"(\w+) = (\d+),", re.search(r"enum class Ties[^{]*{([^}]*)}", header).group(1)))
    assert {k: int(v) for k, v in ties.items()} == {rule: i for i, rule in enumerate(TIE_RULES)}
    assert int(re.search(r"kLeavesAdaptive = (\d+);", header).group(1)) == uniforms.LEAVES_ADAPTIVE
    constants = dict(uniforms.GLSL_CONSTANTS)
    assert constants == {"TIES_ROBUST": 0, "TIES_PAPER": 1, "LEAVES_ADAPTIVE": 0}
    text = programs.source("nearest_neighbours.comp")
    assert "#define TIES_PAPER 1" in text and "ties == TIES_PAPER" in text


def test_what_gl_refuses_is_what_the_registry_says_it_does_not_support():
    from ploc.reference.tools import executions

    gl = executions.get("gl")
    assert set(uniforms.REFUSED) == {f.name for f in dataclasses.fields(Config)} - set(gl.supports)
    assert gl.refusal(Config(radius=3, ties="paper", leaves="adaptive", morton_bits=63, radius_schedule="grow",
                             morton_extended=True)) is None


def test_a_config_field_gl_does_not_encode_stops_the_build(monkeypatch):
    """A field added to Config fails every GL build, even at its default, until uniforms.py
    says how GL carries it; listed as refused, it builds at its default and nowhere else."""
    later = dataclasses.make_dataclass("LaterConfig", [("future_knob", int, dataclasses.field(default=0))],
                                       bases=(Config,), frozen=True)
    boxes = scene("builtin:teaching").boxes
    with pytest.raises(ConfigError, match=r"no encoding for Config\.future_knob"):
        build_gl(boxes, later())
    monkeypatch.setitem(uniforms.REFUSED, "future_knob", "a knob of a later Config")
    assert build_gl(boxes, later()).bvh.digest() == build(boxes, Config(), impl="sequential").digest
    with pytest.raises(ConfigError, match=r"does not implement Config\.future_knob = 1: a knob of a later"):
        build_gl(boxes, later(future_knob=1))
