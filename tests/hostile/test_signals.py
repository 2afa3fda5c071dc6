"""Signals and exits: an interrupt is one line and exit 128 + signal (130 for SIGINT), and leaves no
temporary file; no exception reaches the user as a traceback.

The real signals run in child processes, started together (one batch, so the suite pays for the
interpreter start once per signal in parallel): each writes a large trace, the test waits until
the temporary file exists, then sends the signal mid-write. The rest raise the same exceptions
inside this process (the CLI turns SIGTERM and SIGHUP into `Interrupted`), which is faster and
exact about where the interrupt lands.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from ploc.reference.cli import main as cli
from tests.hostile.harness import MB, run_cli

SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
WRITE = ["trace", "builtin:random:n=100000", "--impl", "vectorized", "-o", "big.trace", "--json"]
DEADLINE = 90.0


def _ploc(folder: Path, argv: list[str], **kw) -> subprocess.Popen:
    env = dict(os.environ, PYTHONIOENCODING="utf-8", **kw.pop("env", {}))
    return subprocess.Popen([sys.executable, "-m", "ploc.reference.cli.main", *argv], cwd=folder, env=env,
                            stdout=kw.pop("stdout", subprocess.DEVNULL), stderr=subprocess.PIPE, **kw)


def _wait(process: subprocess.Popen) -> tuple[int, bytes]:
    """(exit status, stderr) of a finished child."""
    stderr = process.stderr.read()
    return process.wait(), stderr


# A child's ru_maxrss counts its parent's peak before the exec (Linux carries the old address
# space's high-water mark over into the new process), so a child of this pytest worker would
# report the worker's own peak, whatever ran in it before. Each signalled `ploc` is therefore
# started by a small spawner, which prints its pid, then its peak resident kB from wait4, and
# exits with its status; its stderr is the spawner's, its stdout /dev/null.
SPAWNER = r"""
import os, sys
pid = os.posix_spawn(sys.executable, [sys.executable, "-m", "ploc.reference.cli.main", *sys.argv[1:]], os.environ,
                     file_actions=[(os.POSIX_SPAWN_OPEN, 1, os.devnull, os.O_WRONLY, 0)])
print(pid, flush=True)
_, status, usage = os.wait4(pid, 0)
print(usage.ru_maxrss, flush=True)
code = os.waitstatus_to_exitcode(status)
sys.exit(code if code >= 0 else 128 - code)
"""


def _spawned_ploc(folder: Path, argv: list[str]) -> tuple[subprocess.Popen, int]:
    """(the spawner, the pid of its `ploc` child)."""
    spawner = subprocess.Popen([sys.executable, "-c", SPAWNER, *argv], cwd=folder,
                               env=dict(os.environ, PYTHONIOENCODING="utf-8"), stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE)
    return spawner, int(spawner.stdout.readline())


def _wait_spawned(spawner: subprocess.Popen) -> tuple[int, bytes, int]:
    """(exit status, stderr, peak resident kB) of the spawner's finished `ploc` child."""
    peak_kb = int(spawner.stdout.readline())
    code, stderr = _wait(spawner)
    return code, stderr, peak_kb


def test_signals_mid_write_leave_nothing(tmp_path):
    folders = {s: tmp_path / s.name for s in SIGNALS}
    for folder in folders.values():
        folder.mkdir()
    # One extra child checks that a file name which is not UTF-8 is printed, not a crash, on a
    # UTF-8 stream; another that a reader who closes the pipe early gets no complaint.
    odd = tmp_path / "odd"
    odd.mkdir()
    children = {s: _spawned_ploc(folders[s], WRITE) for s in SIGNALS}
    name_child = _ploc(odd, ["build", os.fsdecode(b"caf\xe9.obj")])
    pipe_child = _ploc(odd, ["scenes", "--json"], stdout=subprocess.PIPE)
    pipe_child.stdout.close()
    start = time.monotonic()
    sent = {}
    while len(sent) < len(children) and time.monotonic() - start < DEADLINE:
        for s, (_, pid) in children.items():
            if s not in sent and any(p.name.startswith(".") for p in folders[s].iterdir()):
                os.kill(pid, s)  # the temporary trace exists: the write is under way
                sent[s] = time.monotonic() - start
        time.sleep(0.005)
    results = {s: _wait_spawned(spawner) for s, (spawner, _) in children.items()}
    assert set(sent) == set(SIGNALS), f"no temporary file seen for {set(SIGNALS) - set(sent)}: {results}"
    for s, (code, stderr, rss_kb) in results.items():
        lines = stderr.decode().strip().splitlines()
        assert code == 128 + s, f"{s.name}: exit {code}; stderr {stderr[-500:]!r}"
        assert lines == [f"ploc: interrupted ({s.name})"], f"{s.name}: {stderr[-500:]!r}"
        assert list(folders[s].iterdir()) == [], f"{s.name} left {[(p.name, p.stat().st_size) for p in folders[s].iterdir()]} after {sent}"
        assert rss_kb * 1024 < 1500 * MB, f"{s.name}: peak resident memory {rss_kb / 1024:.0f} MB"
    code, stderr = _wait(name_child)
    assert code == 2 and stderr.count(b"\n") == 1 and b"caf\\udce9.obj: file not found" in stderr, stderr
    code, stderr = _wait(pipe_child)
    assert code == 0 and stderr == b"", stderr
    assert list(odd.iterdir()) == []


def _scene(folder: Path) -> str:
    path = folder / "scene.npy"
    np.save(path, np.random.default_rng(0).random((200, 3, 3), dtype=np.float32))
    return str(path)


@pytest.mark.parametrize("raised, code, line", [
    (KeyboardInterrupt(), 130, "ploc: interrupted (SIGINT)"),
    (cli.Interrupted(signal.SIGTERM), 143, "ploc: interrupted (SIGTERM)"),
    (cli.Interrupted(signal.SIGHUP), 129, "ploc: interrupted (SIGHUP)"),
    (MemoryError(), 2, "ploc: error: out of memory"),
    (RecursionError(), 2, "ploc: error: input nested too deeply"),
    (RuntimeError("a bug\nover two lines"), 2, "ploc: error: internal error: RuntimeError: a bug over two lines"),
    (OSError(28, "No space left on device"), 2, "ploc: error:"),
])
def test_an_exception_mid_write_is_one_line_and_removes_the_temporary(tmp_path, monkeypatch, raised, code, line):
    """Raised from inside the archive writer, after the temporary file exists."""
    scene = _scene(tmp_path)
    calls = []
    original = np.lib.format.write_array

    def interrupt(*args, **kwargs):
        calls.append(1)
        if len(calls) == 3:
            assert any(p.name.startswith(".") for p in tmp_path.iterdir()), "the temporary file should exist"
            raise raised
        return original(*args, **kwargs)

    monkeypatch.setattr(np.lib.format, "write_array", interrupt)
    outcome = run_cli(["build", scene, "--impl", "vectorized", "--out", str(tmp_path / "out.bvh"), "--no-metrics"], tmp_path)
    assert outcome.code == code, outcome.stderr
    lines = outcome.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(line), outcome.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scene.npy"]


def test_ploc_traceback_shows_our_bugs(tmp_path, monkeypatch):
    monkeypatch.setenv("PLOC_TRACEBACK", "1")
    monkeypatch.setattr("ploc.reference.cli.build.load_scene", lambda spec: (_ for _ in ()).throw(RuntimeError("bug")))
    with pytest.raises(RuntimeError, match="bug"):
        cli.main(["build", "builtin:teaching"])


def test_handlers_are_restored(tmp_path):
    before = {s: signal.getsignal(s) for s in SIGNALS}
    run_cli(["build", "builtin:teaching", "--json", "--no-metrics", "--impl", "vectorized"], tmp_path)
    assert {s: signal.getsignal(s) for s in SIGNALS} == before


def test_a_signal_inside_a_writes_bookkeeping_is_raised_after_it():
    """The window between creating a temporary file and recording it (signals.signals_held): a
    signal there is kept and raised again when the window closes, so the unwinding that follows
    finds the file recorded and removes it. Blocking the signal alone would not do: the kernel may
    hand it to another thread, and Python runs the handler in the main thread regardless."""
    import signal as sig

    from ploc.reference.io import signals

    seen = []

    def handler(signum, frame):
        if signals.defer_signal(signum):
            seen.append("held")
            return
        seen.append("raised")
        raise KeyboardInterrupt

    previous = sig.signal(sig.SIGHUP, handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            with signals.signals_held():
                sig.raise_signal(sig.SIGHUP)
                seen.append("section finished")
    finally:
        sig.signal(sig.SIGHUP, previous)
    assert seen == ["held", "section finished", "raised"]


def test_a_signal_inside_zipfiles_bookkeeping_leaves_no_complaint_at_exit(tmp_path, monkeypatch):
    """A signal between zipfile marking a member open and handing out its writer leaves the
    ZipFile believing a member is open; its close (and its finaliser at exit) would then raise
    "Can't close the ZIP file while there is an open writing handle". write_archive drops such a
    zip unclosed: the interrupt propagates, nothing is left behind, and no finaliser complains."""
    import gc
    import zipfile

    import numpy as np

    from ploc.reference.io.archive import write_archive

    members = []
    real_init = zipfile._ZipWriteFile.__init__

    def init(self, *args, **kwargs):
        members.append(1)
        if len(members) == 2:  # the second member: _writing is already set
            raise KeyboardInterrupt
        real_init(self, *args, **kwargs)

    monkeypatch.setattr(zipfile._ZipWriteFile, "__init__", init)
    unraisable = []
    monkeypatch.setattr(sys, "unraisablehook", unraisable.append)
    with pytest.raises(KeyboardInterrupt):
        write_archive(tmp_path / "cut.trace", {"format": "ploc-trace"}, {"a": np.arange(4)})
    gc.collect()
    assert unraisable == [] and list(tmp_path.iterdir()) == []
