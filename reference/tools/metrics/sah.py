"""The SAH cost as a reported metric, with selectable constants.

    C = (c_T · Σ_interior SA(v) + c_I · Σ_leaves SA(v) · n(v)) / SA(root)

computed in float64 from the final node boxes (bvh.sah_cost), so equal trees report equal costs.
The paper reports c_T = 3, c_I = 2 (PAPER); a cost with other constants answers what the tree
costs for another traversal/intersection ratio, e.g. (1, 1) counts node and primitive tests
equally. Constants given as "T,I" strings come from the command line.
"""

from __future__ import annotations

from ploc.reference.spec.bvh import Bvh, sah_cost
from ploc.reference.spec.errors import ConfigError

PAPER = (3.0, 2.0)


def parse_constants(text: str) -> tuple[float, float]:
    """"3,2" -> (3.0, 2.0); a ConfigError naming the text otherwise."""
    try:
        c_t, c_i = (float(part) for part in text.split(","))
    except ValueError:
        raise ConfigError(f"SAH constants must be 'c_T,c_I' (two positive numbers), got {text!r}") from None
    if not (c_t > 0 and c_i > 0):
        raise ConfigError(f"SAH constants must be positive, got {text!r}")
    return c_t, c_i


def sah_report(bvh: Bvh, constants: tuple[float, float] = PAPER) -> dict:
    c_t, c_i = constants
    return {"c_t": c_t, "c_i": c_i, "cost": sah_cost(bvh, c_t, c_i)}
