"""Every writer on a full disk: one line naming the output file, exit 2, nothing left, no hang.

A full disk is made with RLIMIT_FSIZE in a child (SIGXFSZ ignored): the kernel then fails the
first write past the limit with EFBIG exactly where a full filesystem fails it with ENOSPC, and
it needs no mount, no root and no special folder, so it runs the same everywhere. The writers run
in one child under a timeout (a writer that deadlocks on a failed write fails the test, not CI). A stream writer (`--json`
to /dev/full) must also end in one line, not a complaint at exit.
"""

from __future__ import annotations

import json
import os
import resource
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from ploc.reference import Config, build, load_scene
from ploc.reference.io import save_trace

LIMIT = 256  # bytes any child may write to one file
TIMEOUT = 120


def _limited():
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (LIMIT, LIMIT))


def _writers(trace: Path) -> dict[str, list[str]]:
    t = str(trace)
    return {
        "build --out": ["build", "builtin:city", "--impl", "vectorized", "--out", "OUT.bvh"],
        "build --trace": ["build", "builtin:city", "--impl", "vectorized", "--trace", "OUT.trace"],
        "trace -o": ["trace", "builtin:city", "--impl", "vectorized", "-o", "OUT.trace"],
        "view --save": ["view", t, "--save", "OUT.png", "--views", "scene"],
        "animate -o gif": ["animate", t, "-o", "OUT.gif", "--max-frames", "2", "--dpi", "40", "--views", "scene"],
        "rerun -o": ["rerun", t, "-o", "OUT.rrd"],
        "render -o": ["render", t, "-o", "OUT.png", "--panels", "clusters"],
        "stress --output": ["stress", "--no-files", "--case", "n=3", "--impl", "vectorized", "--output", "OUT.json"],
    }


# One child runs every writer in turn (one interpreter start, imports paid once), each in its own
# folder, and prints (exit code, stderr) per writer as JSON; the parent's timeout catches a hang.
DRIVER = """
import contextlib, io, json, os, sys
from ploc.reference.cli.main import main
results = []
for folder, argv in json.loads(sys.argv[1]):
    os.chdir(folder)
    err = io.StringIO()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
        try:
            code = main(argv)
        except SystemExit as e:
            code = e.code
    results.append((code, err.getvalue()))
sys.__stdout__.write(json.dumps(results))
"""


def test_every_writer_on_a_full_disk_names_its_file(tmp_path):
    trace = tmp_path / "input.trace"
    save_trace(build(load_scene("builtin:teaching"), Config(), impl="vectorized", record=True).trace, trace)
    writers = _writers(trace)
    jobs = []
    for k, argv in enumerate(writers.values()):
        folder = tmp_path / f"w{k}"
        folder.mkdir()
        jobs.append((str(folder), argv))
    try:
        child = subprocess.run([sys.executable, "-c", DRIVER, json.dumps(jobs)], preexec_fn=_limited, capture_output=True,
                               timeout=TIMEOUT, env=dict(os.environ, PYTHONIOENCODING="utf-8"))
    except subprocess.TimeoutExpired as e:
        raise AssertionError(f"a writer still ran after {TIMEOUT} s on a full disk (a deadlock): {e.stderr!r}") from None
    assert child.returncode == 0, child.stderr.decode()[-2000:]
    failures = []
    for (name, argv), (folder, _), (code, stderr) in zip(writers.items(), jobs, json.loads(child.stdout)):
        out = next(a for a in argv if a.startswith("OUT."))
        expected = f"ploc: error: {out}: File too large"
        if code != 2 or stderr.strip().splitlines() != [expected]:
            failures.append(f"{name}: exit {code}, stderr {stderr[-600:]!r}, expected {expected!r}")
        left = sorted(p.name for p in Path(folder).iterdir())
        if left:
            failures.append(f"{name}: left {left}")
    assert not failures, "\n".join(failures)


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full (Linux)")
def test_a_full_stream_is_one_line():
    child = subprocess.run([sys.executable, "-m", "ploc.reference.cli.main", "build", "builtin:teaching", "--json",
                            "--impl", "vectorized"], stdout=open("/dev/full", "w"), stderr=subprocess.PIPE, timeout=TIMEOUT)
    lines = child.stderr.decode().strip().splitlines()
    assert child.returncode == 2 and lines == ["ploc: error: <stdout>: No space left on device"], (child.returncode, lines)
