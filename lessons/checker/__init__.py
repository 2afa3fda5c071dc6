"""`ploc lesson check N FILE`: the checker, one job per module.

    judge.py      check(): the learner's function on its boundary cases and pipeline runs
    runs.py       the pipeline runs: reference traces, the learner's run, the first divergence
    probes.py     what a boundary case reports (Probe) and the readable forms of values
    hints.py      a divergence in words, and the facts around it
    figure.py     the picture of the first difference (a PNG of this run's own)
    traces.py     --save-trace: the two runs as traces, never over an input
    learner.py    importing the learner's file, their line in an error, borrowed functions
    limits.py     the per-call time limit; SystemExit never passes
    isolation.py  the whole check in a child process; the learner's output bounded
    report.py     the result as JSON and as the printed report

What is checked for each exercise is the exercise's own declaration (a lesson's checks.py).
"""

from __future__ import annotations


def check(*args, **kwargs):
    from ploc.lessons.checker.judge import check as run

    return run(*args, **kwargs)


def check_isolated(*args, **kwargs):
    from ploc.lessons.checker.isolation import check_isolated as run

    return run(*args, **kwargs)
