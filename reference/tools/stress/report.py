"""The stress report: a cases x executions table and a hostile-files table (rich), and JSON.

A cell reads `pass 7/7` when every config of the case gave a valid tree and the reference's
trace; `refused 4/7` when the execution refused some configs (a ConfigError for an option it has
not mirrored) and passed the rest; `FAIL` with the first problem otherwise.
"""

from __future__ import annotations

from rich.table import Table

from ploc.reference.tools.stress.cases import CASES

STYLE = {"pass": "green", "refused": "yellow", "fail": "bold red", "unavailable": "dim"}


def cell(outcome) -> str:
    status = outcome.status
    if status == "unavailable":
        return "[dim]n/a[/dim]"
    text = f"{'FAIL' if status == 'fail' else status} {outcome.passed}/{outcome.configs}"
    return f"[{STYLE[status]}]{text}[/{STYLE[status]}]"


def cases_table(results: dict, impls: list[str]) -> Table:
    table = Table(title="stress cases x executions (valid tree + the sequential reference's trace, per config)")
    table.add_column("group")
    table.add_column("case")
    table.add_column("N", justify="right")
    for impl in impls:
        table.add_column(impl, justify="center")
    sizes = {case.name: case for case in CASES}
    for name, row in results.items():
        case = sizes[name]
        table.add_row(case.group, name, str(len(case.primitives())), *(cell(row[impl]) for impl in impls))
    return table


def problems(results: dict) -> list[str]:
    """Lines for under the table: each failure, and each execution's refusals and absence once."""
    lines, refused, unavailable = [], {}, {}
    for name, row in results.items():
        for impl, outcome in row.items():
            if outcome.unavailable:
                unavailable[impl] = outcome.unavailable
            lines += [f"{name} / {impl}: {text}" for text in outcome.failures]
            for text in outcome.refused:
                refused.setdefault(impl, {}).setdefault(text, []).append(name)
    notes = [f"{impl}: n/a here: {reason}" for impl, reason in unavailable.items()]
    for impl, texts in refused.items():
        notes += [f"{impl} refused, in {len(cases)} cases: {text}" for text, cases in texts.items()]
    return notes + lines


def files_table(outcomes) -> Table:
    table = Table(title="hostile files (loader, then `ploc build --out`: exit 2 and no file left for bad input)")
    table.add_column("file")
    table.add_column("result", justify="center")
    table.add_column("seconds", justify="right")
    table.add_column("message")
    for outcome in outcomes:
        verdict = "[green]pass[/green]" if outcome.ok else "[bold red]FAIL[/bold red]"
        message = outcome.message.split(": ", 1)[-1] if outcome.ok else outcome.message
        table.add_row(outcome.name, verdict, f"{outcome.seconds:.3f}", message)
    return table


def to_json(results: dict, impls: list[str], files=None, fuzz=None) -> dict:
    cases = {case.name: case for case in CASES}
    report = {
        "executions": impls,
        "cases": [{"name": name, "group": cases[name].group, "what": cases[name].what,
                   "primitives": len(cases[name].primitives()),
                   "results": {impl: outcome.to_json() for impl, outcome in row.items()}}
                  for name, row in results.items()],
    }
    if files is not None:
        report["files"] = [outcome.to_json() for outcome in files]
    if fuzz is not None:
        report["fuzz"] = fuzz
    report["ok"] = passed(results, files, fuzz)
    return report


def passed(results: dict, files=None, fuzz=None, allow_refused: bool = False) -> bool:
    allowed = {"pass", "unavailable", *(("refused",) if allow_refused else ())}
    ok = all(outcome.status in allowed for row in results.values() for outcome in row.values())
    ok &= all(outcome.ok for outcome in files or ())
    ok &= not (fuzz or {}).get("problems")
    return ok
