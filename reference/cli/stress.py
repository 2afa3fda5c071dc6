"""`ploc stress`: run the stress suite over every registered PLOC execution and report it.

    ploc stress                         every case x every execution, then the hostile files
    ploc stress --impl vectorized --case n= --no-files
    ploc stress --fuzz 60               also mutate the seed files for 60 seconds
    ploc stress --json -o report.json   the report as JSON (on stdout and/or in a file)
    ploc stress --bench scale|plan|refit   the benchmarks (reference/tools/stress/*.py); not tests

Exit code 0 when everything passed (an unavailable GPU execution is no failure; an execution
refusing a config is one unless --allow-refused), 1 otherwise.
"""

from __future__ import annotations

import json
import sys

from rich.console import Console

from ploc.reference.cli.common import check_outputs, emit_json

BENCHES = ("scale", "plan", "refit")


def register(sub) -> None:
    from ploc.reference.tools import executions

    p = sub.add_parser("stress", help="the stress suite: extreme and degenerate scenes, hostile files")
    p.add_argument("--impl", action="append", choices=executions.names(),
                   help="execution to test (repeatable; default: every registered PLOC execution)")
    p.add_argument("--case", action="append", help="run this case (a full name, or a part of names; repeatable)")
    p.add_argument("--group", action="append", choices=["limits", "degenerate", "sizes", "radius"],
                   help="run the cases of this group (repeatable)")
    p.add_argument("--no-files", action="store_true", help="skip the hostile files")
    p.add_argument("--fuzz", type=float, default=0.0, metavar="SECONDS",
                   help="also fuzz the loaders with mutated seed files for this long")
    p.add_argument("--allow-refused", action="store_true",
                   help="exit 0 even if an execution refused a config it does not implement")
    p.add_argument("--bench", choices=BENCHES, help="run a benchmark instead (see reference/tools/stress/)")
    p.add_argument("--triangles", type=int, default=None,
                   help="--bench scale: triangles to build (default 10M, tiled from dragon_res2)")
    p.add_argument("--json", action="store_true", help="print the report as one JSON object")
    p.add_argument("--output", "-o", help="also write the JSON report to this file")
    p.set_defaults(run=run_stress)


def _check_case_names(parts: list[str]) -> None:
    """Each --case must name a case or part of one: a typo that selects nothing must not pass as "all passed"."""
    from ploc.reference.spec.errors import ConfigError
    from ploc.reference.tools.stress.cases import CASES

    names = [case.name for case in CASES]
    for part in parts:
        if not any(part == name or part in name for name in names):
            raise ConfigError(f"--case {part!r} names no stress case; the cases are: {', '.join(names)}")


def run_stress(args) -> int:
    if args.bench:
        return _run_bench(args)
    from ploc.reference.tools import executions
    from ploc.reference.tools.stress import hostile, report
    from ploc.reference.tools.stress.runner import run_cases, selected_cases

    check_outputs((args.output, "--output"))
    if not args.fuzz >= 0:
        from ploc.reference.spec.errors import ConfigError

        raise ConfigError(f"--fuzz must be a number of seconds >= 0, got {args.fuzz}")
    impls = args.impl or executions.names()
    _check_case_names(args.case or [])
    cases = selected_cases(args.case, args.group)
    with _progress(len(cases) * len(impls), enabled=not args.json) as step:
        results = run_cases(cases, impls, progress=lambda case, impl: step(f"{case.name} / {impl}"))
    files = None if args.no_files else [hostile.check_file(case, cli=args.cli) for case in hostile.FILES]
    fuzz = hostile.fuzz(args.fuzz) if args.fuzz > 0 else None
    document = report.to_json(results, impls, files, fuzz)
    ok = report.passed(results, files, fuzz, allow_refused=args.allow_refused)
    document["ok"] = ok
    if args.output:
        from ploc.reference.io.files import atomic_path
        with atomic_path(args.output) as tmp:
            tmp.write_text(json.dumps(document, indent=1, sort_keys=True))
    if args.json:
        emit_json(document)
        return 0 if ok else 1
    out = Console()
    out.print(report.cases_table(results, impls))
    for line in report.problems(results):
        out.print(f"  {line}", highlight=False, soft_wrap=True)
    if files is not None:
        out.print(report.files_table(files))
    if fuzz is not None:
        out.print(f"fuzz: {fuzz['mutants']} mutants in {fuzz['seconds']:.0f} s, {fuzz['loaded']} loaded as valid scenes, "
                  f"{len(fuzz['problems'])} problems", highlight=False)
        for problem in fuzz["problems"]:
            out.print(f"  {problem}", highlight=False, soft_wrap=True)
    out.print("all passed" if ok else "FAILED", style="green" if ok else "bold red")
    return 0 if ok else 1


def _run_bench(args) -> int:
    from ploc.reference.tools.stress import plan_bench, refit_bench, scale

    module = {"scale": scale, "plan": plan_bench, "refit": refit_bench}[args.bench]
    options = {"impls": args.impl}
    if args.bench == "scale" and args.triangles:
        options["triangles"] = args.triangles
    document = module.run(progress=not args.json, **options)
    if args.output:
        from ploc.reference.io.files import atomic_path
        with atomic_path(args.output) as tmp:
            tmp.write_text(json.dumps(document, indent=1, sort_keys=True))
    if args.json:
        emit_json(document)
    else:
        Console().print(module.table(document))
    return 0


class _progress:
    """A progress bar over (case, execution) pairs on stderr; silent when not a terminal."""

    def __init__(self, total: int, enabled: bool) -> None:
        self.total, self.enabled = total, enabled and sys.stderr.isatty()
        self.bar = None

    def __enter__(self):
        if not self.enabled:
            return lambda label: None
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

        self.bar = Progress(TextColumn("stress"), BarColumn(), MofNCompleteColumn(), TextColumn("{task.description}"),
                            TimeElapsedColumn(), transient=True, console=Console(stderr=True))
        self.bar.__enter__()
        task = self.bar.add_task("", total=self.total)
        first = [True]

        def step(label: str) -> None:
            if not first[0]:
                self.bar.advance(task)
            first[0] = False
            self.bar.update(task, description=label)
        return step

    def __exit__(self, *exc):
        if self.bar is not None:
            self.bar.__exit__(*exc)
        return False
