"""Plant each bug of tests/mutation/mutants.py and record which independent tests kill it.

    .venv/bin/python -m tests.mutation.run                  # every mutant, a table on stdout
    .venv/bin/python -m tests.mutation.run sa-no-dz-dx      # some of them
    .venv/bin/python -m tests.mutation.run --markdown out.md

Each mutant runs in a fresh pytest process (tests/mutation/plant.py plants it in memory) over
the independent checks only: the first-principles trace checker, the brute-force nearest-
neighbour oracle, the derived golden values, the property test that runs the checker, and the
termination bounds. The executions are narrowed to the two Python builds the bug is planted in
(PLOC_EXECUTIONS), so no comparison with the compiled native or GL builds, which do not share
the Python source, can catch it for them. An unmutated run comes first: it must pass, or no kill
means anything. The exit status is 1 when a mutant survives or is stale.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from tests.mutation.mutants import MUTANTS

ROOT = Path(__file__).resolve().parents[2]
INDEPENDENT = ["tests/test_trace_checker.py", "tests/test_oracle.py", "tests/test_golden.py",
               "tests/test_properties.py::test_every_run_follows_the_rules", "tests/test_termination.py",
               "tests/oracles/test_sah_oracle.py"]
EXECUTIONS = "sequential,vectorized"


def run_pytest(mutant: str | None, tests: list[str]) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        report = Path(tmp) / "report.json"
        env = dict(os.environ, PLOC_EXECUTIONS=EXECUTIONS, PLOC_MUTANT_REPORT=str(report))
        env.pop("PLOC_STRICT", None)
        if mutant:
            env["PLOC_MUTANT"] = mutant
        else:
            env.pop("PLOC_MUTANT", None)
        cmd = [sys.executable, "-m", "pytest", "-p", "tests.mutation.plant", "-q", "-n", "0", "-p", "no:cacheprovider",
               "-k", "not caught",  # the checker-can-fail tests judge the checker, not the build
               "-o", "addopts=", *tests]
        start = time.perf_counter()
        proc = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True)
        seconds = time.perf_counter() - start
        data = json.loads(report.read_text()) if report.exists() else {"failed": [], "stale": []}
        data.update(returncode=proc.returncode, seconds=seconds, tail=proc.stdout[-2000:] + proc.stderr[-2000:])
        return data


def killers(failed: list[str]) -> str:
    """Failing test ids grouped by test function, with how many of its cases failed."""
    groups: dict[str, int] = {}
    for nodeid in failed:
        groups[nodeid.split("[")[0]] = groups.get(nodeid.split("[")[0], 0) + 1
    return ", ".join(f"{name.replace('tests/', '')} ({count})" for name, count in groups.items())


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", help="mutants to run (default: all)")
    parser.add_argument("--markdown", help="also write the table to this file")
    args = parser.parse_args(argv)
    chosen = [m for m in MUTANTS if not args.names or m.name in args.names]
    baseline = run_pytest(None, INDEPENDENT)
    if baseline["returncode"] != 0:
        print("the unmutated run fails; fix that first:\n" + baseline["tail"])
        return 2
    print(f"unmutated: pass ({baseline['seconds']:.1f} s)")
    rows, survivors = [], 0
    for mutant in chosen:
        result = run_pytest(mutant.name, INDEPENDENT)
        if result["stale"]:
            verdict, survivors = f"STALE: {result['stale']}", survivors + 1
        elif not result["failed"]:
            verdict, survivors = "SURVIVED", survivors + 1
        else:
            verdict = killers(result["failed"])
        rows.append(f"| `{mutant.name}` | {mutant.what} | {verdict} |")
        print(f"{mutant.name}: {len(result['failed'])} failing tests ({result['seconds']:.1f} s)", flush=True)
    table = "\n".join(["| planted bug | what | killed by (failing cases) |", "|---|---|---|", *rows])
    print(table)
    if args.markdown:
        Path(args.markdown).write_text(table + "\n")
    return 1 if survivors else 0


if __name__ == "__main__":
    sys.exit(main())
