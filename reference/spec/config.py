"""Build parameters: one documented `Config` shared by every execution.

Every execution (sequential, vectorized, native, CUDA, GL) takes the same `Config` and must give
the same tree for it, bit for bit. The fields, their types, defaults, ranges, spellings and the
words that refuse a bad value are declared once, in schema/config.py; this module makes the
dataclass from that table, and `make schemas` makes the C++, Rust and CLI copies from it.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ploc.reference.spec.errors import ConfigError
from ploc.reference.spec.schema import config as schema
from ploc.reference.spec.schema.config import GROW_WARMUP  # noqa: F401  (re-exported: Config.radius_at's warm-up)

TIE_RULES = schema.BY_NAME["ties"].choices
MORTON_BITS = schema.BY_NAME["morton_bits"].choices
RADIUS_SCHEDULES = schema.BY_NAME["radius_schedule"].choices
MORTON_AXES = schema.BY_NAME["morton_axes"].choices


def _is_int(value) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _valid(field: schema.Field, value) -> bool:
    """Whether `value` is a value of `field` (leaves is checked by normalise_leaves)."""
    kind = field.kind
    if kind == "int":
        return _is_int(value) and field.minimum <= value <= field.maximum
    if kind == "choice":
        return _is_int(value) and value in field.choices
    if kind == "enum":
        return isinstance(value, str) and value in field.choices
    if kind == "bool":
        return isinstance(value, bool)
    if kind == "float32":  # positive and finite as every execution holds it: in float32
        if not (_is_int(value) or isinstance(value, float)) or not 0 < value < math.inf:
            return False
        with np.errstate(over="ignore"):
            return 0 < float(np.float32(min(value, 1e39))) < math.inf
    raise AssertionError(f"schema/config.py: kind {kind!r} of {field.name} has no check")


class _ConfigMethods:
    """What a Config does besides holding its fields (the fields come from schema.FIELDS)."""

    def __post_init__(self) -> None:
        for field in schema.FIELDS:
            value = getattr(self, field.name)
            if field.kind == "leaves":
                object.__setattr__(self, field.name, normalise_leaves(value))
            elif not _valid(field, value):
                raise ConfigError(field.refusal(value))
        for rule in schema.RULES:
            if all(getattr(self, name) == value for name, value in rule.when):
                raise ConfigError(rule.message)

    @property
    def collapses(self) -> bool:
        """Whether subtree collapsing runs at all ("1" leaves the binary tree as it is)."""
        return self.leaves != "1"

    @property
    def max_leaf_size(self) -> int | None:
        """The fixed leaf size cap, or None in adaptive mode."""
        return None if self.leaves == "adaptive" else int(self.leaves)

    def radius_at(self, iteration: int) -> int:
        """The search radius of iteration `iteration` (0-based) under the radius schedule."""
        if self.radius_schedule == "fixed":
            return self.radius
        return min(self.radius, max(1, iteration - GROW_WARMUP + 2))

    def replace(self, **changes) -> "Config":
        return dataclasses.replace(self, **changes)

    def to_json(self) -> dict:
        return dataclasses.asdict(self)

    @classmethod
    def from_json(cls, data: dict) -> "Config":
        unknown = set(data) - set(schema.BY_NAME)
        if unknown:
            raise ConfigError(schema.UNKNOWN_FIELDS.format(names=", ".join(sorted(unknown))))
        return cls(**data)


def _docstring() -> str:
    lines = ["Parameters of one PLOC build (schema/config.py declares each field).", ""]
    for f in schema.FIELDS:
        lines.append(f"{f.name} = {f.default!r}: {f.help}. {f.doc}")
    lines += ["", "All these defaults keep every tree bit-identical to the executions that predate them."]
    return "\n".join(lines)


Config = dataclasses.make_dataclass(
    "Config", [(f.name, type(f.default), dataclasses.field(default=f.default)) for f in schema.FIELDS],
    bases=(_ConfigMethods,), frozen=True, namespace={"__doc__": _docstring()})
Config.__module__ = __name__  # pickles and reprs as ploc.reference.spec.config.Config


def normalise_leaves(value) -> str:
    """Accept 1, "1", "adaptive" or an integer >= 1 (as int or decimal digits); the canonical string."""
    field = schema.BY_NAME["leaves"]
    text = str(value).strip().lower()
    if text == "adaptive":
        return text
    size = int(text) if text.isascii() and text.isdigit() else 0
    if not field.minimum <= size <= field.maximum:
        raise ConfigError(field.refusal(value))
    return str(size)
