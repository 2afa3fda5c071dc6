"""Pieces every subcommand shares: build options, JSON output, progress bars."""

from __future__ import annotations

import contextlib
import json
import sys

from ploc.reference.spec.config import MORTON_AXES, MORTON_BITS, TIE_RULES, Config


def add_build_options(p) -> None:
    from ploc.reference.tools import executions

    p.add_argument("scene", help="builtin:NAME[:k=v,...] or a mesh / .npy file (see `ploc scenes`)")
    p.add_argument("--impl", default="auto", choices=["auto", *executions.names(kind=None)],
                   help="which execution builds the tree (default: auto, the fastest available)")
    p.add_argument("--radius", "-r", type=int, default=Config.radius, help="search radius r (default 14)")
    p.add_argument("--ties", choices=TIE_RULES, default=Config.ties, help="tie rule (default robust)")
    p.add_argument("--leaves", default=Config.leaves,
                   help="1 (binary tree), adaptive (SAH collapse) or a maximum leaf size N (default 1)")
    p.add_argument("--morton", choices=[*map(str, MORTON_BITS), "auto"], default=str(Config.morton_bits),
                   help="Morton code bits; auto: 63 when many primitives crowd 30-bit cells (default 30)")
    p.add_argument("--morton-axes", choices=[*MORTON_AXES, "auto"], default=Config.morton_axes,
                   help="nonflat leaves flat axes out of the codes; auto: the same (default all)")


def config_from(args) -> Config:
    """The Config the options give; a field set to `auto` keeps its default (see auto_from)."""
    bits = Config.morton_bits if args.morton == "auto" else int(args.morton)
    axes = Config.morton_axes if args.morton_axes == "auto" else args.morton_axes
    return Config(radius=args.radius, ties=args.ties, leaves=args.leaves, morton_bits=bits, morton_axes=axes)


def auto_from(args) -> tuple[str, ...]:
    """The Config fields left to the build plan (`auto` on the command line)."""
    return tuple(name for name, value in (("morton_bits", args.morton), ("morton_axes", args.morton_axes))
                 if value == "auto")


def emit_json(obj) -> None:
    json.dump(obj, sys.stdout, indent=2, sort_keys=True)
    sys.stdout.write("\n")


@contextlib.contextmanager
def cluster_progress(n: int, enabled: bool, label: str = "clustering"):
    """A progress bar from N clusters down to one; a no-op when output is not a terminal."""
    if not enabled or n < 50_000 or not sys.stderr.isatty():
        yield None
        return
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    with Progress(TextColumn(label), BarColumn(), TextColumn("{task.fields[clusters]} clusters"),
                  TimeElapsedColumn(), transient=True) as bar:
        task = bar.add_task(label, total=n - 1, clusters=n)
        yield lambda clusters: bar.update(task, completed=n - clusters, clusters=clusters)
