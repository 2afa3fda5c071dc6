"""Pieces every subcommand shares: build options, JSON output, progress bars."""

from __future__ import annotations

import contextlib
import json
import sys

from ..config import MORTON_BITS, TIE_RULES, Config


def add_build_options(p) -> None:
    from .. import executions

    p.add_argument("scene", help="builtin:NAME[:k=v,...] or a mesh / .npy file (see `ploc scenes`)")
    p.add_argument("--impl", default="auto", choices=["auto", *executions.names(kind=None)],
                   help="which execution builds the tree (default: auto, the fastest available)")
    p.add_argument("--radius", "-r", type=int, default=Config.radius, help="search radius r (default 14)")
    p.add_argument("--ties", choices=TIE_RULES, default=Config.ties, help="tie rule (default robust)")
    p.add_argument("--leaves", default=Config.leaves,
                   help="1 (binary tree), adaptive (SAH collapse) or a maximum leaf size N (default 1)")
    p.add_argument("--morton", type=int, choices=MORTON_BITS, default=Config.morton_bits,
                   help="Morton code bits (default 30)")


def config_from(args) -> Config:
    return Config(radius=args.radius, ties=args.ties, leaves=args.leaves, morton_bits=args.morton)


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
