"""The build plan (design section 6): look at the scene, decide what to run, and say why.

Every decision here is one that cannot change the tree (a clamped radius sees the same window, a
skipped collapse with one primitive per leaf is the identity); decisions that could change it are
the user's parameters. `ploc build --explain` prints the plan; `--json` includes it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from . import executions
from .config import Config


@dataclass
class Plan:
    impl: str
    primitives: int
    radius: int
    decisions: list[tuple[str, str]] = field(default_factory=list)  # (what, why)

    def to_json(self) -> dict:
        return {"impl": self.impl, "primitives": self.primitives, "radius": self.radius,
                "decisions": [{"decision": d, "reason": r} for d, r in self.decisions]}

    def explain(self) -> str:
        lines = [f"plan for {self.primitives} primitives: run {self.impl!r}"]
        lines += [f"  - {d}: {r}" for d, r in self.decisions]
        return "\n".join(lines)


def make_plan(n: int, config: Config, impl: str = "auto") -> Plan:
    decisions = []
    if impl == "auto":
        impl = _auto_impl(n, decisions)
    else:
        executions.get(impl)
        decisions.append((f"execution {impl}", "chosen by the user"))
    if n <= 2:
        decisions.append(("trivial path", f"N = {n}: {'a single leaf' if n == 1 else 'one merge'}, no search needed"))
    radius = min(config.radius, max(n - 1, 1))
    if radius < config.radius:
        decisions.append((f"radius clamped to {radius}", f"only {n} clusters exist; a wider window sees the same clusters"))
    if config.collapses:
        decisions.append((f"collapse ({config.leaves})", "multi-primitive leaves were asked for"))
    else:
        decisions.append(("collapse skipped", "one primitive per leaf: the binary tree is the result"))
    decisions.append((f"{config.morton_bits}-bit Morton codes", "as configured"))
    return Plan(impl=impl, primitives=n, radius=radius, decisions=decisions)


def _auto_impl(n: int, decisions: list) -> str:
    for name in ("native",):  # fastest CPU execution first, when registered and usable
        if name in executions.REGISTRY and executions.get(name).unavailable() is None:
            decisions.append((f"execution {name}", "auto: the fastest execution available here"))
            return name
    decisions.append(("execution vectorized", "auto: the fastest execution available here"))
    return "vectorized"
