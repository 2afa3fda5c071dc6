"""The `ploc` console script: an interrupt wins from the first import to the last write.

The CLI's modules import numpy, rich and every subcommand, which takes a noticeable fraction of a
second; a Ctrl-C then would end in Python's KeyboardInterrupt traceback. So the handlers are
installed here, before any of that is imported: until `main` installs its own (which unwind the
stack, so that temporary outputs are removed), a signal prints the CLI's one line and exits with
128 + its number at once. Nothing has been written before `main` runs, and nothing is written
after it returns, so there is nothing to leave behind, and a Ctrl-C after it is ignored.
"""

import os
import signal
import sys

SIGNALS = tuple(getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, name))


def _exit_at_once(signum, frame):
    os.write(2, f"ploc: interrupted ({signal.Signals(signum).name})\n".encode())
    os._exit(128 + signum)


def run() -> int:
    for s in SIGNALS:
        signal.signal(s, _exit_at_once)
    from ploc.reference.cli.main import main

    status = main()
    # Python's finalisation gives SIGINT back its default action and then tears the modules (and
    # libraries' threads, rerun's among them) down for a fraction of a second: a Ctrl-C then
    # would end a finished command by the signal, its status lost. The work is done and written.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    return status


if __name__ == "__main__":
    sys.exit(run())
