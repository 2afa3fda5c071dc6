"""Per-stage times of a GL build, for benchmarks only (a normal build records nothing).

Stages are keyed by the step vocabulary (ploc.reference.spec.steps): a step name, a fused pass
("mutual_merges+compaction") or "total"; any other key is refused, timed or not, so a stage can
not drift from the names the other executions report. Read backs that belong to no step (the
cluster count between rounds, the binary tree at the end) count only towards "total".

When enabled, every stage ends with `ctx.finish()` so its GPU work is inside its wall-clock
interval; that serialises the pipeline, so a timed build is a little slower than an untimed one
(the benchmark reports both totals).
"""

from __future__ import annotations

import time
from contextlib import contextmanager

from ploc.reference.spec.steps import check_pass_name


class StageTimer:
    def __init__(self, ctx=None) -> None:
        self.ctx = ctx
        self.seconds: dict[str, float] = {}
        self.calls: dict[str, int] = {}

    @property
    def enabled(self) -> bool:
        return self.ctx is not None

    @contextmanager
    def __call__(self, stage: str):
        check_pass_name(stage)
        if self.ctx is None:
            yield
            return
        self.ctx.finish()
        start = time.perf_counter()
        yield
        self.ctx.finish()
        self.seconds[stage] = self.seconds.get(stage, 0.0) + time.perf_counter() - start
        self.calls[stage] = self.calls.get(stage, 0) + 1


NO_TIMER = StageTimer()
