"""Build the egui debugger with cargo, showing a progress bar of the crates compiled.

Cargo prints one JSON message per compiled crate with `--message-format json-render-diagnostics`;
the bar counts them against the number of packages the binary depends on (from `cargo tree`,
normal and build dependencies, this host only). Cargo's own status lines (including "Blocking
waiting for file lock", when a background build of `make demo` holds the target folder) go to
the bar's description; the last ones are printed if the build fails.
"""

from __future__ import annotations

import collections
import json
import subprocess
import sys
import threading
from pathlib import Path


def _host() -> str | None:
    try:
        out = subprocess.run(["rustc", "-vV"], capture_output=True, text=True, timeout=30).stdout
    except (OSError, subprocess.SubprocessError):
        return None
    return next((line.split(":", 1)[1].strip() for line in out.splitlines() if line.startswith("host:")), None)


def crate_count(cargo: str, crate: Path) -> int | None:
    """How many artifacts the binary's build makes (its packages, the crate's own library and binary),
    from `cargo tree` (normal and build dependencies, this host only), or None if cargo cannot say."""
    host = _host()
    if host is None:
        return None
    command = [cargo, "tree", "--locked", "--offline", "-e", "normal,build", "--prefix", "none", "--target", host]
    try:
        done = subprocess.run(command, cwd=crate, capture_output=True, text=True, timeout=60)
    except (OSError, subprocess.SubprocessError):
        return None
    packages = {line.split(" (")[0].strip() for line in done.stdout.splitlines() if line.strip()}
    return len(packages) + 1 if done.returncode == 0 and packages else None


def cargo_build(cargo: str, crate: Path, arguments: list[str], what: str) -> int:
    """Run `cargo build ARGUMENTS` in `crate` with a progress bar on stderr; returns cargo's exit status."""
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    total = crate_count(cargo, crate)
    command = [cargo, "build", *arguments, "--message-format", "json-render-diagnostics"]
    print(f"building {what}: {' '.join(['cargo', 'build', *arguments])} (in {crate})", file=sys.stderr, flush=True)
    process = subprocess.Popen(command, cwd=crate, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               errors="replace")
    status = collections.deque(maxlen=40)  # cargo's last status and error lines, shown on failure
    progress = Progress(TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
                        TextColumn("crates"), TimeElapsedColumn(), console=Console(stderr=True))
    task = progress.add_task("starting cargo", total=total)

    def read_status() -> None:
        for line in process.stderr:
            status.append(line.rstrip())
            if line.lstrip().startswith("Blocking"):  # another cargo (make demo's background build) holds the lock
                progress.update(task, description="waiting for the background build")

    reader = threading.Thread(target=read_status, daemon=True)
    reader.start()
    with progress:
        for line in process.stdout:
            try:
                message = json.loads(line)
            except ValueError:
                continue
            if message.get("reason") == "compiler-artifact" and "custom-build" not in message["target"]["kind"]:
                progress.advance(task)
                progress.update(task, description=f"compiling {message['target']['name']}")
        code = process.wait()
        reader.join(timeout=10)
        done = progress.tasks[0].completed
        progress.update(task, total=done, description="built" if code == 0 else "failed")
    if code != 0:
        print("\n".join(status), file=sys.stderr)
    return code
