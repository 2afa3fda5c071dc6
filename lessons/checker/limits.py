"""Guards around a learner's function: a time limit per call, and no exit that passes for success.

`guarded(function, name, seconds)` wraps the learner's step so that every call

- ends after `seconds` of wall time with `TimeLimit`, raised from inside the learner's code by a
  SIGALRM timer (`signal.setitimer`), so an infinite loop stops with a message instead of
  hanging the checker. `TimeLimit` derives from BaseException, so a learner's `except Exception`
  cannot swallow it. Signals only reach the main thread; elsewhere the call runs without a limit
  and the checker's subprocess (checker.check_isolated, what `ploc lesson check` uses) has an
  overall deadline instead;
- turns `SystemExit`, raised by the learner's code (an `exit()` or `sys.exit(0)` left in), into
  `LearnerExit`, an ordinary failure of that call: a learner file cannot end the check early with
  exit status 0 and so look as if it had passed.

The same guard wraps importing the learner's file (`guarded_import`).
"""

from __future__ import annotations

import functools
import signal
import threading
import time

DEFAULT_SECONDS = 2.0  # per call: the steps are microseconds; a learner's slow loop is still far inside


class TimeLimit(BaseException):
    """A learner's call ran past its time limit (BaseException: `except Exception` does not catch it)."""

    def __init__(self, name: str, seconds: float, args_text: str = ""):
        self.name, self.seconds, self.args_text = name, seconds, args_text
        call = f"{name}({args_text})" if args_text else f"{name}()"
        super().__init__(f"{call} did not return within {seconds:g} s: an infinite loop, or a loop that "
                         "never reaches its end condition? (each call gets the same limit)")


class LearnerExit(Exception):
    """The learner's code raised SystemExit: a failure, never a pass."""

    def __init__(self, name: str, code):
        self.code = code
        super().__init__(f"{name} raised SystemExit({code!r}) (an exit() or sys.exit() in your file?): "
                         "the checker counts that as a failure, not a pass")


def _alarm(signum, frame):
    raise _Expired()


class _Expired(BaseException):
    pass


def limited(call, name: str, seconds: float, describe=lambda: ""):
    """Run `call()` under the time limit and the exit guard (see the module docstring)."""
    use_timer = seconds and threading.current_thread() is threading.main_thread()
    previous, outer, start = None, (0.0, 0.0), time.monotonic()
    if use_timer:
        previous = signal.signal(signal.SIGALRM, _alarm)
        outer = signal.setitimer(signal.ITIMER_REAL, seconds)  # an outer timer (a test runner's) is kept
    try:
        return call()
    except _Expired:
        raise TimeLimit(name, seconds, describe()) from None
    except SystemExit as e:
        raise LearnerExit(name, e.code) from None
    finally:
        if use_timer:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, previous)
            if outer[0] > 0:  # give the outer timer back what it had left
                signal.setitimer(signal.ITIMER_REAL, max(outer[0] - (time.monotonic() - start), 1e-3), outer[1])


def guarded(function, name: str, seconds: float = DEFAULT_SECONDS):
    """`function` with every call under `limited`; the TimeLimit message shows that call's arguments."""

    @functools.wraps(function)
    def wrapper(*args, **kwargs):
        return limited(lambda: function(*args, **kwargs), name, seconds, lambda: short_args(args))

    wrapper.learner_function = function
    return wrapper


def guarded_import(load, name: str, seconds: float):
    return limited(load, f"importing {name}", seconds)


def short_args(args, limit: int = 160) -> str:
    text = ", ".join(_short(a) for a in args)
    return text if len(text) <= limit else text[:limit - 3] + "..."


def _short(a) -> str:
    if isinstance(a, (list, tuple)) and len(a) > 8:
        return f"[{len(a)} items]"
    return repr(a)
