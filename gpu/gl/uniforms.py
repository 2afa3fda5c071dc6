"""The Config as GLSL uniforms: every field of ploc.reference.spec.config.Config, in one function.

A uniform that carries a Config value is spelled as the field (`radius`, `ties`, `leaves`, `c_t`,
`c_i`), and the value is the int32, float32 or bool code of the spec's table
(reference/spec/schema/config.py `code`, the same numbers the C++ build holds), so one Config
reads the same in Python, C++ and GLSL:

    radius   int    the iteration's search radius, Config.radius_at(k) (radius_schedule folded in)
    ties     int    the index of the value in the table's choices: TIES_ROBUST 0, TIES_PAPER 1
    leaves   int    LEAVES_ADAPTIVE (0) for "adaptive", else k >= 1, the maximum leaf size
    c_t, c_i float  the SAH constants as float32 (their bytes are written as they are)

The other fields are decided on the host, once per build: morton_bits (the sort's passes and the
code width), morton_extended and morton_axes (the Morton layout, morton.frame_for, whose numbers
reach morton_codes.comp as the frame's uniforms), radius_schedule (folded into `radius`).

Every field of the table is in exactly one of UNIFORMS, HOST_SIDE or REFUSED, so a field added to
the table stops every GL build with an error naming it until this file says how GL carries it, or
lists it in REFUSED: GL does not implement it, the registry's `supports` for gl
(reference/tools/executions.py) leaves it out and so refuses a build that sets it before the
build starts (tests/test_gl_steps.py holds the two equal). The enum constants the shaders compare
with (`GLSL_CONSTANTS`, put into every shader by programs.py) are the table's names and codes.
"""

from __future__ import annotations

import dataclasses
from functools import lru_cache

import numpy as np

from ploc.reference.spec.config import Config
from ploc.reference.spec.errors import ConfigError
from ploc.reference.spec.schema import config as schema

UNIFORMS = ("radius", "ties", "leaves", "c_t", "c_i")  # set as uniforms of the same name
LEAVES_ADAPTIVE = schema.LEAVES_ADAPTIVE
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
    for field in dataclasses.fields(config):  # the instance's fields: a later Config's too
        name, value = field.name, getattr(config, field.name)
        spec = schema.BY_NAME.get(name)
        if name in UNIFORMS and spec is not None:
            value = radius if name == "radius" else schema.code(spec, value)
            out[name] = np.float32(value) if spec.kind == "float32" else value
        elif name in REFUSED:
            if value != field.default:  # build() refuses it first (the registry); a direct call lands here
                raise ConfigError(f"the gl execution does not implement Config.{name} = {value!r}: {REFUSED[name]}")
        elif name not in HOST_SIDE:
            raise ConfigError(f"the gl execution has no encoding for Config.{name} (= {value!r}): say in "
                              f"gpu/gl/uniforms.py how GL carries it, or list it in REFUSED")
    return tuple(out.items())


def glsl_constants() -> tuple[tuple[str, int], ...]:
    """(`#define` name, value) of every enum value a shader compares with, e.g. TIES_PAPER 1."""
    out = [(f"{field.name.upper()}_{option.upper()}", index) for field in schema.FIELDS
           if field.kind == "enum" and field.name in UNIFORMS for index, option in enumerate(field.choices)]
    return tuple(out) + (("LEAVES_ADAPTIVE", LEAVES_ADAPTIVE),)


GLSL_CONSTANTS = glsl_constants()
