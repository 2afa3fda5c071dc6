"""Signals at the file boundary: a section that must finish before the CLI's handler unwinds the stack.

Creating a temporary file and recording it (files.atomic_path) must not be split by SIGINT,
SIGTERM or SIGHUP, or the file would be left behind. The CLI's handler asks `defer_signal` first.
"""

from __future__ import annotations

import contextlib
import signal

# A signal handler that would unwind the stack (the CLI's) first asks `defer_signal`: inside a
# section that must finish (creating a temporary file and recording it), the signal is kept and
# raised again as the section ends. Blocking the signal with pthread_sigmask is not enough: the
# kernel may deliver it to another thread (OpenMP's, numpy's), and Python then runs the handler in
# the main thread at once, mask or not.
_HELD = [0]
_PENDING: list[int] = []


def defer_signal(signum: int) -> bool:
    """For a signal handler: True (and the signal kept) when it arrives inside `signals_held`."""
    if _HELD[0]:
        _PENDING.append(signum)
        return True
    return False


@contextlib.contextmanager
def signals_held():
    """Hold off the handlers that consult defer_signal for the block; a held signal is raised after it."""
    _HELD[0] += 1
    try:
        yield
    finally:
        _HELD[0] -= 1
        if not _HELD[0] and _PENDING:
            signum = _PENDING[0]
            _PENDING.clear()
            signal.raise_signal(signum)
