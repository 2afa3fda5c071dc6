"""`ploc lesson`: list the lessons, run a lesson's code, check a learner's exercise.

    ploc lesson list             the lessons in order, with their exercises
    ploc lesson run N [ARG]      run lessons/lessonNN_*/code.py (what the lesson's page shows)
    ploc lesson check N FILE     run FILE's function inside the reference pipeline and compare traces
    ploc lesson notebooks [N..]  write the lessons as Jupyter notebooks (lessons/notebooks.py)

`check` exits 0 when the function gives the reference's answers on every boundary case and the
reference's run bit for bit on every pipeline case, 1 when it does not (the inputs, both values,
the first differing iteration, step and cluster, and a picture), 2 for a bad lesson or file. It
runs the learner's code in a child process with a time limit per call (ploc.lessons.checker).
"""

from __future__ import annotations

import argparse
import math

from ploc.reference.cli.common import emit_json

TIME_LIMIT_RANGE = (0.001, 600.0)  # seconds per call of the learner's function: a step takes microseconds


def time_limit(text: str) -> float:
    """--time-limit SECONDS: a finite number in TIME_LIMIT_RANGE, else one line saying so."""
    low, high = TIME_LIMIT_RANGE
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and low <= value <= high):
        raise argparse.ArgumentTypeError(f"{text!r} is not a time limit: give seconds from {low:g} to {high:g}")
    return value


def register(sub) -> None:
    p = sub.add_parser("lesson", help="the lessons: list them, run their code, check your exercise")
    lesson_sub = p.add_subparsers(dest="lesson_command", required=True, metavar="ACTION")

    ls = lesson_sub.add_parser("list", help="the lessons in order, with their exercises")
    ls.add_argument("--json", action="store_true", help="print one JSON object")
    ls.set_defaults(run=run_list)

    nb = lesson_sub.add_parser("notebooks", help="write each lesson as a Jupyter notebook (from lesson.md and code.py)")
    nb.add_argument("numbers", type=int, nargs="*", metavar="N", help="the lessons to write (default: all)")
    nb.add_argument("--out", default="notebooks", help="the folder to write NN_slug.ipynb into (default notebooks/)")
    nb.set_defaults(run=run_notebooks)

    run = lesson_sub.add_parser("run", help="run a lesson's code.py")
    run.add_argument("number", type=int, help="lesson number (see `ploc lesson list`)")
    run.add_argument("code_args", nargs="*", metavar="ARG",
                     help="arguments for the lesson's code, where its page offers them (lesson 9: a scene)")
    run.set_defaults(run=run_code)

    check = lesson_sub.add_parser("check", help="check your exercise against the reference, trace against trace")
    check.add_argument("number", type=int, help="lesson number (see `ploc lesson list`)")
    check.add_argument("file", help="your copy of the lesson's exercise.py, with the function filled in "
                                    "(a name that starts with '-': put it after --)")
    check.add_argument("--json", action="store_true", help="print one JSON object")
    check.add_argument("--save-trace", metavar="OUT.trace",
                       help="write your run (of the first case that differs) as a trace, and the reference's beside "
                            "it as OUT.reference.trace, for ploc view, ploc compare and ploc debug")
    check.add_argument("--figure", metavar="PNG",
                       help="where to draw the first difference (default: a file in the system's temp folder)")
    check.add_argument("--open", action="store_true",
                       help="when it differs, open the first difference in ploc view (a window: needs a display)")
    check.add_argument("--time-limit", type=time_limit, default=None, metavar="SECONDS",
                       help=f"the limit on each call of your function (default 2 s; {TIME_LIMIT_RANGE[0]:g} to "
                            f"{TIME_LIMIT_RANGE[1]:g})")
    check.set_defaults(run=run_check)


def run_list(args) -> int:
    from ploc.lessons import LESSONS, ROOT

    rows = [{"number": x.number, "title": x.title, "folder": str(x.folder.relative_to(ROOT.parent)),
             "exercise": None if x.exercise is None else
             {"function": x.exercise.function, "summary": x.exercise.summary,
              "template": str(x.template.relative_to(ROOT.parent))}} for x in LESSONS]
    if args.json:
        emit_json({"lessons": rows})
        return 0
    from rich.console import Console
    from rich.table import Table

    table = Table(title="PLOC Lab lessons")
    for column in ("#", "lesson", "exercise"):
        table.add_column(column)
    for row in rows:
        ex = row["exercise"]
        table.add_row(str(row["number"]), row["title"], "-" if ex is None else f"{ex['function']}(): {ex['summary']}")
    Console().print(table)
    # The paths on lines of their own, never wrapped or cut by the table: a learner copies them.
    print("files (the page lesson.md and code.py in each folder; the template to copy for the exercise):")
    for row in rows:
        ex = row["exercise"]
        print(f"  {row['number']:2d}  {row['folder']}/" + ("" if ex is None else f"   exercise: {ex['template']}"))
    print("run a lesson's code: ploc lesson run N;  check your exercise: ploc lesson check N FILE")
    return 0


def run_notebooks(args) -> int:
    from ploc.lessons import get
    from ploc.lessons.notebooks import write

    for number in args.numbers:
        get(number)  # a bad number is the caller's error, before anything is written
    written = write(args.out, args.numbers or None)
    print(f"wrote {len(written)} notebooks to {args.out}/ (open them with jupyter lab {args.out})")
    return 0


def run_code(args) -> int:
    from ploc import lessons

    lessons.get(args.number)
    lessons.run_code(args.number, args.code_args)
    return 0


def run_check(args) -> int:
    # In a child process: nothing in the learner's file (an exit, a hang, a crash) can pass for success.
    from ploc.lessons.checker.isolation import check_isolated
    from ploc.lessons.checker.limits import DEFAULT_SECONDS
    from ploc.lessons.checker.traces import derived_paths
    from ploc.reference.cli.common import check_outputs, check_source_file

    check_source_file(args.file)  # the reading and writing boundaries (reference/io)
    derived = derived_paths(args.save_trace, [args.file])[1] if args.save_trace is not None else None
    check_outputs((args.save_trace, "--save-trace"), (derived, "the reference's trace (from --save-trace)"),
                  (args.figure, "--figure"), inputs=[args.file])
    result = check_isolated(args.number, args.file, save_trace=args.save_trace, figure=args.figure,
                            seconds=args.time_limit or DEFAULT_SECONDS)
    report = result.pop("report")
    if args.json:
        emit_json(result)
    else:
        print(report)
    if args.open and not result["matches"]:
        _open_first_difference(result.get("traces") or {}, args.cli)
    return 0 if result["matches"] else 1


def _open_first_difference(traces: dict, cli) -> None:
    """`ploc view` on the saved run, at the first difference where the judge named it."""
    import shlex
    import sys

    command = traces.get("open") or (["ploc", "view", traces["yours"]] if traces.get("yours") else None)
    if not command:
        print("--open: no trace of the first difference was saved (see the report above)", file=sys.stderr)
        return
    print(f"opening: {shlex.join(command)}", file=sys.stderr)
    cli(command[1:])  # the CLI's own main (cli/main.py hands it to every subcommand)
