"""`ploc lesson`: list the lessons, run a lesson's code, check a learner's exercise.

    ploc lesson list             the lessons in order, with their exercises
    ploc lesson run N            run lessons/NN_*/code.py (what the lesson's page shows)
    ploc lesson check N FILE     run FILE's function inside the reference pipeline and compare traces

`check` exits 0 when the function gives the reference's run bit for bit on every case, 1 when it
does not (naming the first differing iteration, step and cluster), 2 for a bad lesson or file.
"""

from __future__ import annotations

from ploc.reference.cli.common import emit_json


def register(sub) -> None:
    p = sub.add_parser("lesson", help="the lessons: list them, run their code, check your exercise")
    lesson_sub = p.add_subparsers(dest="lesson_command", required=True, metavar="ACTION")

    ls = lesson_sub.add_parser("list", help="the lessons in order, with their exercises")
    ls.add_argument("--json", action="store_true", help="print one JSON object")
    ls.set_defaults(run=run_list)

    run = lesson_sub.add_parser("run", help="run a lesson's code.py")
    run.add_argument("number", type=int, help="lesson number (see `ploc lesson list`)")
    run.set_defaults(run=run_code)

    check = lesson_sub.add_parser("check", help="check your exercise against the reference, trace against trace")
    check.add_argument("number", type=int, help="lesson number (see `ploc lesson list`)")
    check.add_argument("file", help="your copy of the lesson's exercise.py, with the function filled in")
    check.add_argument("--json", action="store_true", help="print one JSON object")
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
        table.add_row(str(row["number"]), f"{row['title']}\n[dim]{row['folder']}[/dim]",
                      "-" if ex is None else f"{ex['function']}(): {ex['summary']}\n[dim]{ex['template']}[/dim]")
    Console().print(table)
    print("run a lesson's code: ploc lesson run N;  check your exercise: ploc lesson check N FILE")
    return 0


def run_code(args) -> int:
    import ploc.lessons

    lessons.get(args.number)
    lessons.run_code(args.number)
    return 0


def run_check(args) -> int:
    from ploc.lessons.checker import check

    result = check(args.number, args.file)
    if args.json:
        emit_json(result.to_json())
    else:
        print(result.report())
    return 0 if result.matches else 1
