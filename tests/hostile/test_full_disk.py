"""Every writer on a full disk: one line naming the output file, exit 2, nothing left, no hang.

A full disk is made with RLIMIT_FSIZE in each child (SIGXFSZ ignored): the kernel then fails the
first write past the limit with EFBIG exactly where a full filesystem fails it with ENOSPC, and
it needs no mount, no root and no special folder, so it runs the same everywhere. Each writer runs
in a child under a timeout (a writer that deadlocks on a failed write fails the test, not CI);
they start together so the interpreter start is paid once in parallel. A stream writer (`--json`
to /dev/full) must also end in one line, not a complaint at exit.
"""

from __future__ import annotations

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
        "view --save": ["view", t, "--save", "OUT.png"],
        "animate -o gif": ["animate", t, "-o", "OUT.gif", "--max-frames", "3", "--dpi", "40"],
        "rerun -o": ["rerun", t, "-o", "OUT.rrd"],
        "render -o": ["render", t, "-o", "OUT.png", "--panels", "clusters"],
        "stress --output": ["stress", "--no-files", "--case", "n=3", "--impl", "vectorized", "--output", "OUT.json"],
    }


def test_every_writer_on_a_full_disk_names_its_file(tmp_path):
    trace = tmp_path / "input.trace"
    save_trace(build(load_scene("builtin:teaching"), Config(), impl="vectorized", record=True).trace, trace)
    children = {}
    for k, (name, argv) in enumerate(_writers(trace).items()):
        folder = tmp_path / f"w{k}"
        folder.mkdir()
        children[name] = (folder, subprocess.Popen(
            [sys.executable, "-m", "ploc.reference.cli.main", *argv], cwd=folder, preexec_fn=_limited,
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=dict(os.environ, PYTHONIOENCODING="utf-8")))
    failures = []
    for name, (folder, child) in children.items():
        try:
            stderr = child.communicate(timeout=TIMEOUT)[1].decode()
        except subprocess.TimeoutExpired:
            child.kill()
            child.communicate()
            failures.append(f"{name}: still running after {TIMEOUT} s on a full disk (a deadlock)")
            continue
        lines = stderr.strip().splitlines()
        out = next(a for a in _writers(trace)[name] if a.startswith("OUT."))
        expected = f"ploc: error: {out}: File too large"
        if child.returncode != 2 or lines != [expected]:
            failures.append(f"{name}: exit {child.returncode}, stderr {stderr[-600:]!r}, expected {expected!r}")
        left = sorted(p.name for p in folder.iterdir())
        if left:
            failures.append(f"{name}: left {left}")
    assert not failures, "\n".join(failures)


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full (Linux)")
def test_a_full_stream_is_one_line():
    child = subprocess.run([sys.executable, "-m", "ploc.reference.cli.main", "build", "builtin:teaching", "--json",
                            "--impl", "vectorized"], stdout=open("/dev/full", "w"), stderr=subprocess.PIPE, timeout=TIMEOUT)
    lines = child.stderr.decode().strip().splitlines()
    assert child.returncode == 2 and lines == ["ploc: error: <stdout>: No space left on device"], (child.returncode, lines)
