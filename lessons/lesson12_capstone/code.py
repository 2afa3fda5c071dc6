"""Lesson 12: the capstone, the whole PLOC loop in one function, and how it is checked.

Runs the worked solution's loop on the teaching scene through the checker's log, shows what the
loop reported (the codes, the iterations, the merges) and that the trace assembled from it is the
reference's, array for array; then lists the runs of `ploc lesson check 12`. Run it with
`ploc lesson run 12`.
"""

from __future__ import annotations

from ploc.reference import Config, build, load_scene


def one_run(scene_name: str = "builtin:teaching", radius: int = 3) -> None:
    from ploc.lessons import ROOT, load_module
    from ploc.lessons.lesson12_capstone.loop_judge import Run, judge_run

    solution = load_module(ROOT / "solutions" / "lesson12_ploc_loop.py", "lesson12_solution")
    outcome = judge_run(solution.ploc_loop, Run(scene_name, dict(radius=radius)))
    trace = outcome.trace
    counts = [len(trace.iteration(k)["clusters"]) for k in range(trace.iterations)]
    print(f"{scene_name}, r = {radius}: the loop sorted {trace.primitives} primitives and ran {trace.iterations} "
          f"iterations; clusters per iteration {counts}")
    print(f"its trace against the reference's: {outcome.summary}")
    reference = build(load_scene(scene_name), Config(radius=radius), impl="vectorized")
    print(f"its tree's digest {trace.meta['digest'][:16]}, the reference's {reference.bvh.digest()[:16]}")


def checker_runs() -> None:
    from ploc.lessons.lesson12_capstone.checks import RUNS

    print(f"`ploc lesson check 12 FILE` runs your loop on {len(RUNS)} scenes and compares the whole trace:")
    for run in RUNS:
        print(f"  {run}")


def main() -> None:
    one_run()
    print()
    checker_runs()


if __name__ == "__main__":
    main()
