"""`ploc debug TRACE [TRACE_B]`: step through a trace, or diff two, in the egui debugger (viz/egui).

The debugger is a native Rust program (`ploc-debugger`). This runs the freshest build of it that
exists: the optimised one of `make egui` (cargo's `release` profile), else the lean one
(`egui-test` profile: unoptimised, compiled in a fraction of the time) that `make test` builds
and `make demo` starts building in the background. When neither is built, or the crate's sources
are newer than every build, it builds the lean one itself (a minute or two on two cores, with a
progress bar; it waits for a background build that holds cargo's lock), then runs it with the
traces. Cargo's target folder is `viz/egui/target`, or $CARGO_TARGET_DIR. `--check` opens the
traces without a window and prints a summary and, for two traces, the first divergence (as
`ploc compare` does). $PLOC_DEBUGGER names a binary to run instead (an installed copy; then
nothing is built).

Where it opens: `--step` (NAME or NAME:K), and the selection by `--node N` (a node id of the tree)
or by `--cluster S` (the cluster in slot S of the opened step's iteration: what the first
divergence of `ploc compare` calls "cluster S", and `ploc view --cluster` too).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

from ploc.reference.spec.errors import PlocError, TraceError

CRATE = Path(__file__).resolve().parents[2] / "viz" / "egui"
NAME = "ploc-debugger"
# Cargo profiles whose binary `ploc debug` runs, in order of preference: optimised (`make egui`),
# then lean (`make test`, `make demo`'s background build, and the one built here on first use).
PROFILES = ("release", "egui-test")
LEAN = "egui-test"


def register(sub) -> None:
    p = sub.add_parser("debug", help="step through a trace (or diff two) in the egui debugger")
    p.add_argument("trace", help="a trace file (ploc trace SCENE -o FILE.trace)")
    p.add_argument("trace_b", nargs="?", help="a second trace to diff against the first (e.g. a GPU build's)")
    p.add_argument("--step", help="open at this step: morton_codes, sort, collapse or NAME:K (e.g. mutual_merges:3)")
    which = p.add_mutually_exclusive_group()
    which.add_argument("--node", "--select", dest="node", type=int, metavar="NODE",
                       help="select this node of the tree at open (an id of nodes/*; --select is the same)")
    which.add_argument("--cluster", type=int, metavar="SLOT",
                       help="select the cluster in this slot of the opened step's iteration (iteration 0 without "
                            "--step NAME:K): the \"cluster S\" of ploc compare's first divergence and ploc view")
    p.add_argument("--violation", metavar="REPORT.json",
                   help="open at the first broken rule of `ploc verify TRACE --json > REPORT.json`, its node selected, "
                        "a breakpoint on it")
    p.add_argument("--check", action="store_true",
                   help="no window: open the trace(s), print a summary and, for two, the first divergence")
    p.add_argument("--no-build", action="store_true",
                   help="never run cargo: run the newest build there is (even if older than its sources), "
                        "fail if there is none")
    p.set_defaults(run=run_debug)


def target_dir(crate: Path = CRATE) -> Path:
    named = os.environ.get("CARGO_TARGET_DIR")
    return Path(named).resolve() if named else crate / "target"


def _newest_source(crate: Path) -> float:
    files = [crate / "Cargo.toml", crate / "Cargo.lock", *(crate / "src").rglob("*.rs")]
    return max((f.stat().st_mtime for f in files if f.exists()), default=0.0)


def _executable(path: Path) -> bool:
    return path.is_file() and os.access(path, os.X_OK)


def debugger_binary(build: bool = True, crate: Path = CRATE, target: Path | None = None) -> Path:
    """The ploc-debugger to run: $PLOC_DEBUGGER, else the freshest build in `target`, built if needed."""
    named = os.environ.get("PLOC_DEBUGGER")
    if named:
        path = Path(named)
        if not _executable(path):
            raise PlocError(f"PLOC_DEBUGGER={named}: not an executable file")
        return path
    target = target or target_dir(crate)
    built = [target / profile / NAME for profile in PROFILES]
    built = [b for b in built if _executable(b)]
    newest = _newest_source(crate)
    fresh = [b for b in built if b.stat().st_mtime >= newest]
    if fresh:
        return fresh[0]
    if not build or shutil.which("cargo") is None:
        if built:
            # Sources changed but nothing may (or can) be built here: the existing build still runs.
            print(f"note: {built[0]} is older than the sources in {crate}; running it anyway", file=sys.stderr)
            return built[0]
        if not build:
            raise PlocError(f"the debugger is not built (no {NAME} in {target}/{{{','.join(PROFILES)}}}); run "
                            f"`make egui` (optimised, several minutes) or `ploc debug` without --no-build "
                            f"(the lean build, about two minutes)")
        raise PlocError("the debugger is not built and cargo is not installed: install Rust >= 1.95 "
                        "(https://rustup.rs), then run `ploc debug` again or `make egui`")
    from ploc.reference.cli.cargo_build import cargo_build

    binary = target / LEAN / NAME
    code = cargo_build(shutil.which("cargo"), crate, ["--profile", LEAN, "--locked", "--bin", NAME],
                       f"the debugger (lean profile, once) into {target / LEAN}")
    if code != 0 or not _executable(binary):
        raise PlocError(f"cargo build of {crate} failed (exit status {code}); see its output above")
    return binary


def _iteration_of(step: str | None) -> int:
    if step and ":" in step:
        try:
            return int(step.rsplit(":", 1)[1])
        except ValueError:
            raise PlocError(f"--step {step}: the iteration after ':' must be a whole number") from None
    return 0


def node_of_slot(trace_path: str, step: str | None, slot: int) -> int:
    """The node id held by the cluster in `slot` at the start of the iteration that `step` names."""
    from ploc.reference.io.traces import load_trace

    trace = load_trace(trace_path)
    k = _iteration_of(step)
    if not 0 <= k < trace.iterations:
        raise PlocError(f"--step {step}: {trace_path} has iterations 0 .. {trace.iterations - 1}")
    clusters = trace.iteration(k)["clusters"]
    if not 0 <= slot < len(clusters):
        raise PlocError(f"--cluster {slot}: iteration {k} of {trace_path} has {len(clusters)} clusters, "
                        f"in slots 0 .. {len(clusters) - 1}")
    return int(clusters[slot])


def run_debug(args) -> int:
    traces = [args.trace] + ([args.trace_b] if args.trace_b else [])
    from ploc.reference.io.files import regular_input
    for t in traces:
        regular_input(t, TraceError, "trace file")  # a FIFO or a folder is refused here, not by the debugger
    if not args.check and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise PlocError("no display to open the debugger's window on (DISPLAY is not set); "
                        "use --check for a summary without a window, or run it under X (e.g. xvfb-run)")
    node = args.node
    if args.cluster is not None:
        node = node_of_slot(args.trace, args.step, args.cluster)
        print(f"cluster {args.cluster} (slot {args.cluster} of iteration {_iteration_of(args.step)}) is node {node}: "
              f"selecting node {node}", file=sys.stderr)
    command = [str(debugger_binary(build=not args.no_build)), *traces]
    if args.step:
        command += ["--step", args.step]
    if node is not None:
        command += ["--select", str(node)]
    if args.violation:
        command += ["--violation", str(regular_input(args.violation, TraceError, "violation report"))]
    if args.check:
        command.append("--check")
        return subprocess.run(command).returncode
    # The window: the debugger takes this process's place, so signals and the exit status are its own.
    sys.stdout.flush()
    sys.stderr.flush()
    os.execv(command[0], command)
