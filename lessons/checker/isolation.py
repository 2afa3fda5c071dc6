"""The check in a child process (what `ploc lesson check` runs), and what comes back from it.

The child writes its result to a file the parent names; a child that ends without writing it (a
learner's os._exit, a crash, the deadline) is a failure with a message, never a pass. What the
learner's code prints is kept only in part, the first and last OUTPUT_KEPT bytes, read as it comes
(a learner's 300 MB print costs the parent no more than that), decoded with every byte that is not
UTF-8 shown as U+FFFD, and shown on stderr so that `--json` stays one clean object.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import threading
from pathlib import Path

from ploc.lessons.checker.limits import DEFAULT_SECONDS
from ploc.reference.spec.errors import PlocError

OUTPUT_KEPT = 64 * 1024  # bytes of the learner's output kept from its start, and again from its end
CHUNK = 64 * 1024


class KeptOutput:
    """The head and tail of a byte stream, and how much was dropped between them."""

    def __init__(self, keep: int = OUTPUT_KEPT):
        self.keep, self.head, self.tail, self.total = keep, bytearray(), bytearray(), 0

    def add(self, data: bytes) -> None:
        self.total += len(data)
        room = self.keep - len(self.head)
        if room > 0:
            self.head += data[:room]
            data = data[room:]
        if data:
            self.tail += data
            if len(self.tail) > self.keep:
                del self.tail[:len(self.tail) - self.keep]

    def text(self) -> str:
        dropped = self.total - len(self.head) - len(self.tail)
        middle = (f"\n[... {dropped} bytes of your program's output left out; the first and last "
                  f"{self.keep // 1024} KiB are shown ...]\n" if dropped else "")
        return self.head.decode("utf-8", "replace") + middle + self.tail.decode("utf-8", "replace")


def _drain(stream, kept: KeptOutput) -> None:
    while True:
        data = stream.read1(CHUNK) if hasattr(stream, "read1") else stream.read(CHUNK)
        if not data:
            return
        kept.add(data)


def _show(text: str) -> None:
    encoding = getattr(sys.stderr, "encoding", None) or "utf-8"
    sys.stderr.write(text.encode(encoding, "replace").decode(encoding, "replace"))


def check_isolated(number: int, path: str | Path, save_trace=None, figure=None, seconds: float = DEFAULT_SECONDS,
                   deadline: float = 300.0) -> dict:
    """Run `check` in a child process and return its JSON with "report" added."""
    from ploc.lessons import get
    from ploc.lessons.checker.judge import relative

    lesson = get(number)  # a bad lesson number is the caller's error (exit 2), before any child starts
    if not Path(path).is_file():
        raise PlocError(f"{path}: file not found (start from {relative(lesson.template)})")
    with tempfile.TemporaryDirectory(prefix="ploc-check-") as tmp:
        out = Path(tmp) / "result.json"
        cmd = [sys.executable, "-m", "ploc.lessons.checker.isolation", "--result", str(out), "--seconds", repr(seconds)]
        if save_trace is not None:
            cmd += ["--save-trace", str(save_trace)]
        if figure is not None:
            cmd += ["--figure", str(figure) if figure is not False else "none"]
        cmd += ["--", str(number), str(path)]  # after "--": a file named like an option is a file
        env = dict(os.environ, MPLBACKEND="Agg", PYTHONIOENCODING="utf-8:backslashreplace")
        kept = KeptOutput()
        child = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                 env=env)
        reader = threading.Thread(target=_drain, args=(child.stdout, kept), daemon=True)
        reader.start()
        try:
            code = child.wait(timeout=deadline)
        except subprocess.TimeoutExpired:
            child.kill()
            child.wait()
            code = None
        reader.join(timeout=10)
        child.stdout.close()
        if kept.total:
            _show(kept.text())
        if out.is_file():
            data = json.loads(out.read_text(encoding="utf-8"))
            if data.get("error"):
                raise PlocError(data["error"])
            return data
    why = (f"the check did not finish within {deadline:g} s" if code is None else
           f"the check ended with exit status {code} before it had judged your function: something in {path} "
           "ended the process (os._exit? a crash?); that never counts as a pass")
    return {"lesson": number, "function": lesson.exercise.function if lesson.exercise else None, "file": str(path),
            "matches": False, "problem": why, "cases": [], "boundary": [], "figure": None, "traces": {},
            "report": f"lesson {number}: checking {path} against the reference\n  {why}"}


def main(argv=None) -> int:
    import argparse

    from ploc.lessons.checker.judge import check
    from ploc.reference.io.files import atomic_path

    p = argparse.ArgumentParser(description="the checker's child process (ploc lesson check runs it)")
    p.add_argument("number", type=int)
    p.add_argument("file")
    p.add_argument("--result", required=True)
    p.add_argument("--seconds", type=float, default=DEFAULT_SECONDS)
    p.add_argument("--save-trace")
    p.add_argument("--figure")
    args = p.parse_args(argv)
    figure = None if args.figure is None else (False if args.figure == "none" else args.figure)
    try:
        result = check(args.number, args.file, save_trace=args.save_trace, figure=figure, seconds=args.seconds)
        data = dict(result.to_json(), report=result.report())
    except PlocError as e:
        data = {"error": str(e)}
    with atomic_path(Path(args.result)) as tmp:
        tmp.write_text(json.dumps(data), encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
