"""The Config as GLSL uniforms: every field of ploc.reference.spec.config.Config, in one function.

A uniform that carries a Config value is spelled as the field (`radius`, `ties`, `leaves`, `c_t`,
`c_i`), and the values are encoded as the C++ build encodes them (gpu/cuda/include/ploc/config.h),
so one Config reads the same in Python, C++ and GLSL:

    radius   int    the iteration's search radius, Config.radius_at(k) (radius_schedule folded in)
    ties     int    the index of the value in config.TIE_RULES: TIES_ROBUST 0, TIES_PAPER 1
    leaves   int    LEAVES_ADAPTIVE (0) for "adaptive", else k >= 1, the maximum leaf size
    c_t, c_i float  the SAH constants as float32 (their bytes are written as they are)

The other fields are decided on the host, once per build: morton_bits (the sort's passes and the
code width), morton_extended and morton_axes (the Morton layout, morton.frame_for, whose numbers
reach morton_codes.comp as the frame's uniforms), radius_schedule (folded into `radius`).

`config_uniforms` walks the dataclass's fields, so a field added to Config stops every GL build
with an error naming it until this file says how GL carries it, or lists it in REFUSED: GL does
not implement it, the registry's `supports` for gl (reference/tools/executions.py) leaves it out
and so refuses a build that sets it before the build starts (tests/test_gl_steps.py holds the
two equal). The enum constants the shaders compare with are generated here
from the spec's tuples (`GLSL_CONSTANTS`, put into every shader by programs.py), never retyped.
"""

from __future__ import annotations

import dataclasses
from functools import lru_cache

import numpy as np

from ploc.reference.spec.config import TIE_RULES, Config
from ploc.reference.spec.errors import ConfigError

ENUMS = {"ties": TIE_RULES}  # enum fields that reach a shader: value = index in the spec's tuple
LEAVES_ADAPTIVE = 0          # as the C++ Config::kAdaptive
# Fields that shape the build on the host and reach no shader under their own name.
HOST_SIDE = {
    "radius_schedule": "folded into radius: the host sets radius = Config.radius_at(iteration)",
    "morton_bits": "the sort's passes and the Morton layout (morton.frame_for), chosen on the host",
    "morton_extended": "the Morton layout (morton.frame_for), passed as morton_codes.comp's frame uniforms",
    "morton_axes": "the Morton layout (morton.frame_for), passed as morton_codes.comp's frame uniforms",
}
REFUSED: dict[str, str] = {}  # field -> why GL does not implement it (none today: GL implements every field)


def config_uniforms(config: Config, iteration: int = 0) -> dict[str, object]:
    """The uniforms carrying `config` in iteration `iteration`, by Config field name."""
    return dict(_encode(config, config.radius_at(iteration)))


@lru_cache(maxsize=256)  # once per (Config, radius): the host issues an iteration in a few us
def _encode(config: Config, radius: int) -> tuple[tuple[str, object], ...]:
    out: dict[str, object] = {}
    for field in dataclasses.fields(config):
        name, value = field.name, getattr(config, field.name)
        if name == "radius":
            out[name] = radius
        elif name in ENUMS:
            out[name] = ENUMS[name].index(value)
        elif name == "leaves":
            out[name] = LEAVES_ADAPTIVE if value == "adaptive" else int(value)
        elif name in ("c_t", "c_i"):
            out[name] = np.float32(value)
        elif name in REFUSED:
            if value != field.default:  # build() refuses it first (the registry); a direct call lands here
                raise ConfigError(f"the gl execution does not implement Config.{name} = {value!r}: {REFUSED[name]}")
        elif name not in HOST_SIDE:
            raise ConfigError(f"the gl execution has no encoding for Config.{name} (= {value!r}): say in "
                              f"gpu/gl/uniforms.py how GL carries it, or list it in REFUSED")
    return tuple(out.items())


def glsl_constants() -> tuple[tuple[str, int], ...]:
    """(`#define` name, value) of every enum value a shader compares with, e.g. TIES_PAPER 1."""
    out = [(f"{name.upper()}_{option.upper()}", index) for name, options in ENUMS.items()
           for index, option in enumerate(options)]
    return tuple(out) + (("LEAVES_ADAPTIVE", LEAVES_ADAPTIVE),)


GLSL_CONSTANTS = glsl_constants()
