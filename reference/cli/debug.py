"""`ploc debug TRACE [TRACE_B]`: step through a trace, or diff two, in the egui debugger (viz/egui).

The debugger is a native Rust program (`ploc-debugger`). This finds it, builds it with
`cargo build --release --locked` on first use (and again when its sources are newer than the
binary), and runs it with the traces. `--check` opens the traces without a window and prints a
summary and, for two traces, the first divergence (as `ploc compare` does). The binary can also be
named with $PLOC_DEBUGGER (an installed copy; then nothing is built).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

from ploc.reference.spec.errors import PlocError, TraceError

CRATE = Path(__file__).resolve().parents[2] / "viz" / "egui"
BINARY = CRATE / "target" / "release" / "ploc-debugger"


def register(sub) -> None:
    p = sub.add_parser("debug", help="step through a trace (or diff two) in the egui debugger")
    p.add_argument("trace", help="a trace file (ploc trace SCENE -o FILE.trace)")
    p.add_argument("trace_b", nargs="?", help="a second trace to diff against the first (e.g. a GPU build's)")
    p.add_argument("--step", help="open at this step: morton_codes, sort, collapse or NAME:K (e.g. mutual_merges:3)")
    p.add_argument("--select", type=int, metavar="NODE", help="select this node (cluster) at open")
    p.add_argument("--check", action="store_true",
                   help="no window: open the trace(s), print a summary and, for two, the first divergence")
    p.add_argument("--no-build", action="store_true", help="never run cargo; fail if the debugger is not built")
    p.set_defaults(run=run_debug)


def _newest_source(crate: Path) -> float:
    files = [crate / "Cargo.toml", crate / "Cargo.lock", *(crate / "src").rglob("*.rs")]
    return max((f.stat().st_mtime for f in files if f.exists()), default=0.0)


def debugger_binary(build: bool = True, crate: Path = CRATE, binary: Path = BINARY) -> Path:
    """The ploc-debugger to run: $PLOC_DEBUGGER, else the crate's release build, built if needed."""
    named = os.environ.get("PLOC_DEBUGGER")
    if named:
        path = Path(named)
        if not (path.is_file() and os.access(path, os.X_OK)):
            raise PlocError(f"PLOC_DEBUGGER={named}: not an executable file")
        return path
    stale = not binary.is_file() or binary.stat().st_mtime < _newest_source(crate)
    if not stale:
        return binary
    if not build:
        if binary.is_file():
            return binary
        raise PlocError(f"the debugger is not built ({binary} is missing); run `make egui` or drop --no-build")
    cargo = shutil.which("cargo")
    if cargo is None:
        if binary.is_file():
            return binary  # sources changed but no toolchain here: the existing build still runs
        raise PlocError("the debugger is not built and cargo is not installed: install Rust >= 1.95 "
                        "(https://rustup.rs), then run `ploc debug` again or `make egui`")
    print(f"building the debugger: cargo build --release --locked (in {crate}) ...", file=sys.stderr, flush=True)
    done = subprocess.run([cargo, "build", "--release", "--locked"], cwd=crate)
    if done.returncode != 0 or not binary.is_file():
        raise PlocError(f"cargo build of {crate} failed (exit status {done.returncode}); see its output above")
    return binary


def run_debug(args) -> int:
    traces = [args.trace] + ([args.trace_b] if args.trace_b else [])
    from ploc.reference.io.files import regular_input
    for t in traces:
        regular_input(t, TraceError, "trace file")  # a FIFO or a folder is refused here, not by the debugger
    if not args.check and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise PlocError("no display to open the debugger's window on (DISPLAY is not set); "
                        "use --check for a summary without a window, or run it under X (e.g. xvfb-run)")
    command = [str(debugger_binary(build=not args.no_build)), *traces]
    if args.step:
        command += ["--step", args.step]
    if args.select is not None:
        command += ["--select", str(args.select)]
    if args.check:
        command.append("--check")
        return subprocess.run(command).returncode
    # The window: the debugger takes this process's place, so signals and the exit status are its own.
    sys.stdout.flush()
    sys.stderr.flush()
    os.execv(command[0], command)
