"""`ploc`: one entry point, one subcommand per job, and the error boundary of the whole CLI.

Whatever the input, a user sees one line, never a traceback: bad input (a PlocError, an OSError
from reading or writing) exits 2 with `ploc: error: ...`; running out of memory, or any other
exception, exits 2 with one line too (set PLOC_TRACEBACK=1 to see the traceback of the latter, a
bug of ours to report). SIGINT, SIGTERM and SIGHUP unwind the stack like an exception, so every
temporary output file is removed on the way out (files.atomic_path), then exit with the shell's
128 + signal number (130 for Ctrl-C) after one line `ploc: interrupted (SIGINT)`.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import signal
import sys
import threading

from ploc.reference.spec.errors import PlocError
from ploc.reference.cli import bench, build, debug, demo, lesson, stress, tools, verify, viz

SUBCOMMANDS = (build, tools, verify, demo, lesson, viz, bench, stress, debug)
SIGNALS = tuple(getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, name))


class Interrupted(BaseException):
    """A signal asked the run to stop; BaseException, so no `except Exception` swallows it."""

    def __init__(self, signum: int):
        self.signum = signum
        super().__init__(signal.Signals(signum).name)


def _raise_interrupted(signum, frame):
    from ploc.reference.io.signals import defer_signal

    if defer_signal(signum):  # inside a write's bookkeeping: raised again when it is done
        return
    raise Interrupted(signum)


@contextlib.contextmanager
def _signals_unwind():
    """SIGINT, SIGTERM and SIGHUP raise Interrupted while the command runs (main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {s: signal.signal(s, _raise_interrupted) for s in SIGNALS}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


def _interrupt_behind(error: BaseException) -> BaseException | None:
    """The interrupt an exception was raised while handling, if any: zipfile's close, for one,
    raises ValueError when a signal stopped a member's write, and the interrupt must still win."""
    seen = set()
    while error is not None and id(error) not in seen:
        seen.add(id(error))
        if isinstance(error, (Interrupted, KeyboardInterrupt)):
            return error
        error = error.__context__
    return None


class _Parser(argparse.ArgumentParser):
    """argparse, with a usage error as one line like every other error (exit 2)."""

    def error(self, message: str):
        self.exit(2, f"ploc: error: {self.prog}: {' '.join(message.split())} (see `{self.prog} --help`)\n")


def parser() -> argparse.ArgumentParser:
    from ploc.reference.spec import __version__

    p = _Parser(prog="ploc", description="PLOC Lab: build, trace, compare and inspect PLOC BVHs.")
    p.add_argument("--version", action="version", version=f"ploc-lab {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module in SUBCOMMANDS:
        module.register(sub)
    # A subcommand that runs other commands in this process (stress's hostile files) takes the
    # entry point from here, so no subcommand imports this module back.
    p.set_defaults(cli=main)
    return p


def _error(text: str) -> int:
    print(f"ploc: error: {' '.join(str(text).split())}", file=sys.stderr)
    return 2


def _safe_streams() -> None:
    """A file name that is not UTF-8 (surrogate-escaped by Python) prints as escapes, never a crash."""
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(AttributeError, ValueError):
            stream.reconfigure(errors="backslashreplace")


def main(argv: list[str] | None = None) -> int:
    _safe_streams()
    from ploc.reference.io.files import guarding_inputs, remove_temporaries
    try:
        try:
            with _signals_unwind(), guarding_inputs():
                args = parser().parse_args(argv)
                return args.run(args)
        except Exception as e:  # a library's clean-up that failed because a signal cut it short
            behind = _interrupt_behind(e)
            if behind is None:
                raise
            raise behind from None
    except Interrupted as e:
        remove_temporaries()
        print(f"ploc: interrupted ({e})", file=sys.stderr)
        return 128 + e.signum
    except KeyboardInterrupt:  # a SIGINT that arrived before the handler was in place
        remove_temporaries()
        print("ploc: interrupted (SIGINT)", file=sys.stderr)
        return 130
    except PlocError as e:
        return _error(e)
    except SystemExit as e:  # argparse (exit 2 with its line above, 0 for --help); a learner's exit() is the lessons'
        if isinstance(e.code, int) or e.code is None:
            raise
        return _error(e.code)
    except BrokenPipeError:
        # The reader of our output went away (`ploc ... | head`): stop quietly, and keep Python
        # from complaining when it flushes stdout at exit.
        with contextlib.suppress(OSError):
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except OSError as e:  # reading or writing failed (disk full, no permission): no partial file is left
        # Every file write names its file (files.atomic_path); what has no name is a stream.
        return _error(f"{e.filename or '<stdout>'}: {e.strerror or e}")
    except MemoryError:
        return _error("out of memory; lower the input's size or the limits (docs/limits.md)")
    except RecursionError:
        return _error("input nested too deeply (recursion limit reached)")
    except Exception as e:  # a bug of ours, but still one line for the user
        if os.environ.get("PLOC_TRACEBACK"):
            raise
        return _error(f"internal error: {type(e).__name__}: {e} (set PLOC_TRACEBACK=1 for the traceback "
                      "and please report it)")


if __name__ == "__main__":
    sys.exit(main())
