"""`ploc`: one entry point, one subcommand per job. Bad input exits with 2 and one clear line."""

from __future__ import annotations

import argparse
import sys

from ploc.reference.spec.errors import PlocError
from ploc.reference.cli import bench, build, debug, demo, lesson, stress, tools, viz

SUBCOMMANDS = (build, tools, demo, lesson, viz, bench, stress, debug)


def parser() -> argparse.ArgumentParser:
    from ploc.reference.spec import __version__

    p = argparse.ArgumentParser(prog="ploc", description="PLOC Lab: build, trace, compare and inspect PLOC BVHs.")
    p.add_argument("--version", action="version", version=f"ploc-lab {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module in SUBCOMMANDS:
        module.register(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:
        return args.run(args)
    except PlocError as e:
        print(f"ploc: error: {e}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        return 0
    except OSError as e:  # writing an output failed (disk full, no permission): no partial file is left
        print(f"ploc: error: {e.filename or 'output'}: {e.strerror or e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
