"""An interrupt at any moment, from the first import to the last write, exits 128 + signal with one
line and leaves nothing behind; run through the console script `pyproject.toml` declares.

Each child runs the declared entry point exactly as the installed `ploc` script does. The test
waits until the entry point's handlers are installed (the child's /proc status shows SIGTERM
caught: Python itself catches only SIGINT), then sends SIGINT after a delay that lands in the
imports (the first tens of milliseconds), in the scene generation, the build or the write.
"""

from __future__ import annotations

import contextlib

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DELAYS = (0.0, 0.005, 0.02, 0.05, 0.1, 0.2, 0.4, 0.7, 1.0, 1.5)
WORK = ["trace", "builtin:random:n=60000", "--impl", "vectorized", "-o", "out.trace"]


def entry_point() -> tuple[str, str]:
    """(module, function) of the `ploc` script in pyproject.toml."""
    text = (ROOT / "pyproject.toml").read_text()
    match = re.search(r'^ploc\s*=\s*"([\w.]+):(\w+)"', text, re.M)
    assert match, "pyproject.toml declares no `ploc` script"
    return match.group(1), match.group(2)


def _caught(pid: int, signum: int) -> bool:
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False
    mask = int(re.search(r"^SigCgt:\s*([0-9a-f]+)", status, re.M).group(1), 16)
    return bool(mask >> (signum - 1) & 1)


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="needs Linux /proc to see the child's handlers")
def test_an_interrupt_at_any_moment_is_one_line_and_leaves_nothing(tmp_path):
    module, function = entry_point()
    script = f"import sys\nfrom {module} import {function}\nsys.exit({function}())\n"
    children = []
    for k, delay in enumerate(DELAYS):
        folder = tmp_path / f"d{k}"
        folder.mkdir()
        child = subprocess.Popen([sys.executable, "-c", script, *WORK], cwd=folder, stdout=subprocess.DEVNULL,
                                 stderr=subprocess.PIPE, env=dict(os.environ, PYTHONIOENCODING="utf-8"))
        children.append((delay, folder, child))
    interrupted = 0
    for delay, folder, child in children:
        deadline = time.monotonic() + 30
        while not _caught(child.pid, signal.SIGTERM) and child.poll() is None and time.monotonic() < deadline:
            time.sleep(0.0005)
        time.sleep(delay)
        sent = child.poll() is None
        if sent:
            child.send_signal(signal.SIGINT)
        stderr = child.communicate(timeout=60)[1].decode()
        left = sorted(p.name for p in folder.iterdir())
        if not sent:  # it finished first: then it must have finished properly
            assert child.returncode == 0 and left == ["out.trace"], (delay, child.returncode, stderr, left)
            continue
        interrupted += 1
        assert child.returncode == 130, f"delay {delay}: exit {child.returncode}; stderr: {stderr}"
        assert stderr.strip().splitlines() == ["ploc: interrupted (SIGINT)"], f"delay {delay}: {stderr}"
        assert left in ([], ["out.trace"]), f"delay {delay}: left {left}"  # complete, or nothing
    assert interrupted >= len(DELAYS) - 2, "the work ended before most signals: make it longer"


def test_an_interrupt_that_breaks_a_library_clean_up_still_wins(tmp_path, monkeypatch):
    """zipfile's close raises ValueError when a signal stopped a member's write (its handle is
    still open): the user must still see the interrupt, not an "internal error"."""
    import zipfile

    from ploc.reference.cli.main import Interrupted
    from tests.hostile.harness import run_cli

    left_open = []

    def cut_short(self, name, data, *args, **kwargs):
        handle = self.open(name if isinstance(name, str) else name.filename, "w")
        handle.write(b"x")
        left_open.append((handle, self))
        raise Interrupted(signal.SIGHUP)  # as the CLI's handler raises it, mid-write

    monkeypatch.setattr(zipfile.ZipFile, "writestr", cut_short)
    outcome = run_cli(["trace", "builtin:teaching", "--impl", "vectorized", "-o", str(tmp_path / "t.trace")], tmp_path)
    for handle, archive in left_open:  # what the simulated signal left open: its file is closed and gone
        with contextlib.suppress(ValueError, OSError, AttributeError):
            handle.close()
        archive.close()
    assert outcome.code == 128 + signal.SIGHUP, outcome.stderr
    assert outcome.stderr.strip().splitlines() == ["ploc: interrupted (SIGHUP)"]
    assert outcome.created == []


def test_an_interrupt_during_the_rerun_export_is_one_line(tmp_path):
    """The recording is made in memory: an interrupt drops it without rerun's own warning on stderr."""
    pytest.importorskip("rerun")
    from ploc.reference import Config, build, load_scene
    from ploc.reference.io import save_trace

    trace = tmp_path / "in.trace"
    save_trace(build(load_scene("builtin:random:n=30000,seed=1"), Config(), impl="native", record=True).trace, trace)
    out = tmp_path / "out"
    out.mkdir()
    module, function = entry_point()
    script = f"import sys\nfrom {module} import {function}\nsys.exit({function}())\n"
    child = subprocess.Popen([sys.executable, "-c", script, "rerun", str(trace), "-o", str(out / "o.rrd")],
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    while not _caught(child.pid, signal.SIGTERM) and child.poll() is None:
        time.sleep(0.001)
    time.sleep(1.5)  # past the imports (rerun's take about a second): inside the export
    sent = child.poll() is None
    if sent:
        child.send_signal(signal.SIGINT)
    stderr = child.communicate(timeout=60)[1].decode()
    if sent:
        # Either the signal came inside the command (one line, 130, nothing left) or after it had
        # written its output, while Python tore down (ignored: the command's own status stands).
        interrupted = child.returncode == 130 and stderr.strip().splitlines() == ["ploc: interrupted (SIGINT)"]
        finished = child.returncode == 0 and "Traceback" not in stderr
        assert interrupted or finished, (child.returncode, stderr)
        assert sorted(p.name for p in out.iterdir()) == ([] if interrupted else ["o.rrd"])
    else:
        assert child.returncode == 0, stderr


def test_a_ctrl_c_after_the_command_finished_does_not_change_its_status():
    """Python's finalisation restores SIGINT's default before it tears the modules down; a Ctrl-C
    then must not turn a finished command into a death by signal."""
    module, function = entry_point()
    script = (f"import os, signal, sys\nfrom {module} import {function}\n"
              "status = " + function + "()\nos.kill(os.getpid(), signal.SIGINT)\nsys.exit(status)\n")
    done = subprocess.run([sys.executable, "-c", script, "verify", "--rules"], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0 and done.stderr == "", (done.returncode, done.stderr)
