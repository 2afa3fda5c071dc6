"""What `ploc verify` found: the first broken rule (with its place and values), each level's
verdict, the checks a partial trace could not have, and the notes on declared choices."""

from __future__ import annotations

from dataclasses import dataclass, field

from ploc.reference.tools.verify.rules import BY_ID, LEVELS


@dataclass
class Violation(Exception):
    """The first rule the trace breaks, with where (iteration, slot, node, primitive) and the values."""

    rule_id: str
    message: str
    iteration: int | None = None
    slot: int | None = None
    node: int | None = None
    primitive: int | None = None
    values: dict = field(default_factory=dict)
    array: str | None = None  # the trace array (and row) holding the offending value, e.g. iterations/nn[12]

    @property
    def rule(self):
        return BY_ID[self.rule_id]

    @property
    def step(self) -> str:
        return self.rule.step

    @property
    def level(self) -> int:
        return self.rule.level

    def where(self) -> str:
        parts = []
        if self.iteration is not None:
            parts.append(f"iteration {self.iteration}")
        parts.append(f"step {self.step}")
        for name in ("slot", "node", "primitive"):
            if getattr(self, name) is not None:
                parts.append(f"{name} {getattr(self, name)}")
        return ", ".join(parts)

    def __str__(self) -> str:
        return f"[{self.rule_id}] {self.where()}: {self.message}"

    def to_json(self) -> dict:
        return {"rule": self.rule_id, "level": self.level, "step": self.step, "sentence": self.rule.sentence,
                "iteration": self.iteration, "slot": self.slot, "node": self.node, "primitive": self.primitive,
                "values": {k: _plain(v) for k, v in self.values.items()}, "array": self.array,
                "message": self.message, "text": str(self)}


def _plain(v):
    if hasattr(v, "tolist"):
        return v.tolist()
    return v


@dataclass
class LevelResult:
    level: int
    # "pass"; "partial": what the trace holds passed, some checks it could not have; "fail";
    # "absent": nothing of the level is in the trace; "skipped": a lower level failed first
    status: str = "skipped"
    violation: Violation | None = None
    unchecked: list[str] = field(default_factory=list)
    note: str = ""

    def to_json(self) -> dict:
        return {"level": self.level, "meaning": LEVELS[self.level], "status": self.status, "note": self.note,
                "unchecked": self.unchecked, "violation": self.violation.to_json() if self.violation else None}


@dataclass
class Report:
    trace: str
    execution: str
    primitives: int
    iterations: int
    claimed: int  # the level the declared choices claim (4 when they are the specification's)
    choices: dict
    levels: dict[int, LevelResult] = field(default_factory=lambda: {k: LevelResult(k) for k in LEVELS})
    notes: list[str] = field(default_factory=list)
    required: int | None = None  # the level asked for (`ploc verify --level`); None: the claimed one

    @property
    def need(self) -> int:
        return self.claimed if self.required is None else self.required

    @property
    def violation(self) -> Violation | None:
        """The first broken rule of a level required; a level-4 difference of a level-3 trace is not one."""
        for k in sorted(self.levels):
            v = self.levels[k].violation
            if v is not None and k <= self.need:
                return v
        return None

    @property
    def reached(self) -> int:
        """The highest level with no broken rule at or below it (of the rules the trace let us check)."""
        top = 0
        for k in sorted(self.levels):
            status = self.levels[k].status
            if status in ("fail", "skipped"):
                break
            if status != "absent":
                top = k
        return top

    def exit_code(self) -> int:
        """0 when no rule of the levels up to the required one is broken, else 1."""
        return 1 if any(r.status in ("fail", "skipped") for k, r in self.levels.items() if k <= self.need) else 0

    def to_json(self) -> dict:
        return {"trace": self.trace, "execution": self.execution, "primitives": self.primitives,
                "iterations": self.iterations, "claimed": self.claimed, "required": self.need,
                "reached": self.reached, "conforms": self.exit_code() == 0, "choices": self.choices,
                "violation": self.violation.to_json() if self.violation else None,
                "levels": [self.levels[k].to_json() for k in sorted(self.levels)], "notes": self.notes}

    def lines(self) -> list[str]:
        out = []
        v = self.violation
        if v is not None:
            out.append(f"{self.trace}: rule {v.rule_id} broken (level {v.level}) at {v.where()}")
            out.append(f"  rule: {v.rule.sentence}")
            out.append(f"  found: {v.message}")
            if v.array:
                out.append(f"  array: {v.array}")
        else:
            shown = min(self.reached, self.need)
            partial = any(self.levels[k].status in ("partial", "absent") for k in self.levels if k <= shown)
            out.append(f"{self.trace}: conforms to level {shown} ({LEVELS[shown]})"
                       + (", as far as the trace holds (see 'not checked')" if partial else "")
                       if shown else f"{self.trace}: no level could be checked")
        for k in sorted(self.levels):
            r = self.levels[k]
            text = f"  level {k} {r.status}"
            if r.violation is not None and k > self.need:
                text += f": not level {k}, first difference [{r.violation.rule_id}] at {r.violation.where()}: {r.violation.message}"
            elif r.violation is not None:
                text += f": [{r.violation.rule_id}]"
            elif r.note:
                text += f": {r.note}"
            out.append(text)
            for u in r.unchecked:
                out.append(f"    not checked: {u}")
        out += [f"  note: {n}" for n in self.notes]
        return out
