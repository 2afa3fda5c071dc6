"""The trace as the checker sees it: meta.json and whichever arrays the trace holds.

A foreign trace may hold only some of the arrays of docs/trace-format.md; `has` says which, and
every check asks for its arrays before it runs, so a missing one becomes a line of "not checked",
never an error. The arrays present were checked for dtype, shape and index ranges by the reader
(reader.py), so the checks may index with them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

ITERATION_FIELDS = ("clusters", "nn", "distance", "new_node", "next_position")
BVH_FIELDS = ("lo", "hi", "left", "right", "first", "count", "prims")
COLLAPSE_FIELDS = ("primitives", "area", "cost_leaf", "cost_interior", "cost", "collapsible", "state", "new_id")


@dataclass
class TraceData:
    meta: dict
    arrays: dict[str, np.ndarray]
    source: str = "trace"

    @property
    def n(self) -> int:
        return int(self.meta["primitives"])

    @property
    def execution(self) -> str:
        return str(self.meta.get("execution", "unknown"))

    def has(self, *names: str) -> bool:
        return all(name in self.arrays for name in names)

    def missing(self, *names: str) -> list[str]:
        return [name for name in names if name not in self.arrays]

    def __getitem__(self, name: str) -> np.ndarray:
        return self.arrays[name]

    @property
    def iterations(self) -> int:
        return len(self.arrays["iterations/offsets"]) - 1 if self.has("iterations/offsets") else 0

    def iteration(self, k: int, field: str) -> np.ndarray | None:
        name = f"iterations/{field}"
        if name not in self.arrays:
            return None
        off = self.arrays["iterations/offsets"]
        return self.arrays[name][int(off[k]):int(off[k + 1])]

    def has_bvh(self) -> bool:
        return self.has(*(f"bvh/{f}" for f in BVH_FIELDS))

    def has_nodes(self) -> bool:
        return self.has("nodes/lo", "nodes/hi", "nodes/left", "nodes/right")

    def has_collapse(self) -> bool:
        return self.has(*(f"collapse/{f}" for f in COLLAPSE_FIELDS))
