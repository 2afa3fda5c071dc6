"""Build parameters: one documented `Config` shared by every execution.

Every execution (sequential, vectorized, native, CUDA, GL) takes the same `Config` and must give
the same tree for it, bit for bit. Each field says what it costs and what it buys.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from ploc.reference.spec.errors import ConfigError

TIE_RULES = ("robust", "paper")
MORTON_BITS = (30, 63)
RADIUS_SCHEDULES = ("fixed", "grow")
MORTON_AXES = ("all", "nonflat")
GROW_WARMUP = 3  # "grow": iterations 0 .. GROW_WARMUP-1 search with radius 1


@dataclass(frozen=True)
class Config:
    """Parameters of one PLOC build.

    radius:       search radius r: cluster i looks at clusters i-r .. i+r of the current array.
                  Larger r costs O(r) more distance evaluations per cluster per iteration and buys
                  a lower SAH cost (the paper's default is 14; r >= n - 1 is exact agglomerative
                  clustering for tie-free scenes).
    ties:         "robust" (default): equal distances go to the nearer offset, then even i prefers
                  i+1 and odd i prefers i-1 (copies of one triangle finish in ~log2 N iterations).
                  "paper": the lowest index wins (the original code; N-1 iterations for N copies).
    leaves:       "1" keeps one primitive per leaf (the binary tree, no collapsing);
                  "adaptive" collapses subtrees bottom-up by SAH (c_I·SA·n < c_T·SA + C(L) + C(R));
                  an integer k >= 2 collapses every subtree of at most k primitives.
    morton_bits:  30 (10 bits per axis) or 63 (21 bits per axis). 63 bits cost twice the sort key
                  width and buy fewer code collisions on large or very non-uniform scenes.
    c_t, c_i:     SAH constants: cost of a traversal step and of a primitive intersection.
    radius_schedule: "fixed" (default): every iteration searches with `radius`.
                  "grow": radius 1 for the first GROW_WARMUP iterations, then one more per
                  iteration up to `radius` (radius_at). The first iterations hold the most
                  clusters and merge most of them even with r = 1, so this saves most of the
                  search cost; it buys time and may cost SAH (docs/benchmarks.md measures it).
    morton_extended: False (default): plain Morton codes. True: extended Morton codes (Vinkler,
                  Bittner and Havran, HPG 2017): bits of each box's size are interleaved into
                  the code (morton.py), same code width, fewer spatial bits. Costs nothing at
                  build time; may buy SAH on scenes mixing large and small primitives.
    morton_axes:  "all" (default): every axis gets morton_bits // 3 bits. "nonflat": an axis whose
                  centroids do not spread (scale 0, e.g. a planar scene) is left out and its bits go
                  to the other axes (morton.py). Costs nothing; buys finer codes on flat scenes.
                  Not combined with morton_extended (which lays out the bits differently).
    All these defaults keep every tree bit-identical to the executions that predate them.
    """

    radius: int = 14
    ties: str = "robust"
    leaves: str = "1"
    morton_bits: int = 30
    c_t: float = 3.0
    c_i: float = 2.0
    radius_schedule: str = "fixed"
    morton_extended: bool = False
    morton_axes: str = "all"

    def __post_init__(self) -> None:
        if isinstance(self.radius, bool) or not isinstance(self.radius, int) or self.radius < 1:
            raise ConfigError(f"radius must be an integer >= 1, got {self.radius!r}")
        if self.ties not in TIE_RULES:
            raise ConfigError(f"ties must be one of {', '.join(TIE_RULES)}, got {self.ties!r}")
        object.__setattr__(self, "leaves", normalise_leaves(self.leaves))
        if self.morton_bits not in MORTON_BITS:
            raise ConfigError(f"morton_bits must be 30 or 63, got {self.morton_bits!r}")
        for name in ("c_t", "c_i"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and value > 0 and value < float("inf")):
                raise ConfigError(f"{name} must be a positive finite number, got {value!r}")
        if self.radius_schedule not in RADIUS_SCHEDULES:
            raise ConfigError(f"radius_schedule must be one of {', '.join(RADIUS_SCHEDULES)}, got {self.radius_schedule!r}")
        if not isinstance(self.morton_extended, bool):
            raise ConfigError(f"morton_extended must be true or false, got {self.morton_extended!r}")
        if self.morton_axes not in MORTON_AXES:
            raise ConfigError(f"morton_axes must be one of {', '.join(MORTON_AXES)}, got {self.morton_axes!r}")
        if self.morton_axes != "all" and self.morton_extended:
            raise ConfigError("morton_axes='nonflat' does not combine with morton_extended")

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
        fields = {f.name for f in dataclasses.fields(cls)}
        unknown = set(data) - fields
        if unknown:
            raise ConfigError(f"unknown config fields: {', '.join(sorted(unknown))}")
        return cls(**data)


def normalise_leaves(value) -> str:
    """Accept 1, "1", "adaptive" or an integer >= 1 (as int or str); return the canonical string."""
    text = str(value).strip().lower()
    if text == "adaptive":
        return text
    try:
        size = int(text)
    except ValueError:
        size = 0
    if size < 1:
        raise ConfigError(f"leaves must be 1, 'adaptive' or a maximum leaf size >= 1, got {value!r}")
    return str(size)
