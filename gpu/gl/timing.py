"""Per-stage times of a GL build, for benchmarks only (a normal build records nothing).

When enabled, every stage ends with `ctx.finish()` so its GPU work is inside its wall-clock
interval; that serialises the pipeline, so a timed build is a little slower than an untimed one
(the benchmark reports both totals).
"""

from __future__ import annotations

import time
from contextlib import contextmanager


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
