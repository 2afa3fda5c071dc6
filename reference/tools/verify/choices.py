"""The choices an implementation declares in its trace's meta.json, and the specification's.

A trace written by PLOC Lab declares nothing: its choices are the specification's, read from its
Config. A foreign trace may declare, under meta.json "choices" (docs/trace-format.md):

    distance         "float32" | "float64"       the precision of the surface-area distance
    frame            "normalised" | "input"       boxes scaled by 2^-E first, or as given
    ties             "paper" | "robust" | "unspecified"
    morton           "spec" | "own" | "unrecorded" the specification's codes, its own codes in
                                                   morton/codes, or none recorded
    radius           an integer >= 1
    radius_schedule  "fixed" | "grow"
    leaves           "1" | "adaptive" | a maximum leaf size "k"

Anything it leaves out is taken from its Config (meta.json "config"), else from the defaults
below. The schedule's "grow" formula is stated here, apart from the Config that implements it.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

DISTANCES = ("float32", "float64")
FRAMES = ("normalised", "input")
TIES = ("paper", "robust", "unspecified")
MORTON = ("spec", "own", "unrecorded")
SCHEDULES = ("fixed", "grow")
DEFAULT_RADIUS = 14
# The Config fields a level-4 (specification) check needs, with the specification's defaults.
SPEC_DEFAULTS = dict(radius=14, ties="robust", leaves="1", morton_bits=30, c_t=3.0, c_i=2.0,
                     radius_schedule="fixed", morton_extended=False, morton_axes="all")


class ChoiceError(ValueError):
    """meta.json declares a choice this checker does not know."""


@dataclass(frozen=True)
class Choices:
    distance: str = "float32"
    frame: str = "normalised"
    ties: str = "robust"
    morton: str = "spec"
    radius: int = DEFAULT_RADIUS
    radius_schedule: str = "fixed"
    leaves: str = "1"
    declared: tuple = ()  # the keys the trace declared itself (the others came from its Config)

    def radius_at(self, k: int) -> int:
        return self.radius if self.radius_schedule == "fixed" else grow_radius(self.radius, k)

    @property
    def leaf_size(self) -> int | None:
        return int(self.leaves) if self.leaves not in ("1", "adaptive") else None

    def differences_from(self, spec: "Choices") -> list[str]:
        """The declared choices that are not the specification's: why a trace is not level 4."""
        out = []
        for key in ("distance", "frame", "ties", "morton"):
            if getattr(self, key) != getattr(spec, key):
                out.append(f"{key} {getattr(self, key)} (the specification: {getattr(spec, key)})")
        return out

    def to_json(self) -> dict:
        d = asdict(self)
        d["declared"] = list(self.declared)
        return d


def grow_radius(radius: int, k: int) -> int:
    """The "grow" schedule: radius 1 in iterations 0, 1 and 2, then k - 1, capped at the radius."""
    return min(radius, max(1, k - 1))


def spec_config(meta: dict) -> dict:
    """The Config fields of the trace (meta.json "config"), the specification's defaults filling gaps."""
    config = meta.get("config") if isinstance(meta.get("config"), dict) else {}
    return {**SPEC_DEFAULTS, **{k: v for k, v in config.items() if k in SPEC_DEFAULTS}}


def spec_choices(meta: dict) -> Choices:
    c = spec_config(meta)
    return Choices(ties=c["ties"], radius=int(c["radius"]), radius_schedule=c["radius_schedule"],
                   leaves=str(c["leaves"]))


def declared_choices(meta: dict) -> Choices:
    """The trace's choices: meta.json "choices" over its Config's; ChoiceError names a bad one."""
    base = spec_choices(meta)
    given = meta.get("choices", {})
    if not isinstance(given, dict):
        raise ChoiceError(f"meta.json 'choices' is {type(given).__name__}, not an object")
    known = {"distance": DISTANCES, "frame": FRAMES, "ties": TIES, "morton": MORTON, "radius_schedule": SCHEDULES}
    values = {}
    for key, value in given.items():
        if key in known:
            if value not in known[key]:
                raise ChoiceError(f"meta.json choices.{key} is {value!r}; one of {', '.join(known[key])}")
        elif key == "radius":
            if type(value) is not int or value < 1:
                raise ChoiceError(f"meta.json choices.radius is {value!r}; an integer >= 1")
        elif key == "leaves":
            value = str(value)
            if value != "adaptive" and not (value.isdigit() and int(value) >= 1):
                raise ChoiceError(f"meta.json choices.leaves is {value!r}; \"1\", \"adaptive\" or a size >= 1")
        else:
            raise ChoiceError(f"meta.json choices.{key} is not a choice this checker knows "
                              f"({', '.join([*known, 'radius', 'leaves'])})")
        values[key] = value
    fields = {**asdict(base), **values, "declared": tuple(sorted(values))}
    return Choices(**fields)
