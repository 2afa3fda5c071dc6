"""Pieces every subcommand shares: build options, JSON output, progress bars, and the checks of
option values that the readers and writers cannot make alone (empty names, outputs that collide,
limits on procedural parameters; archive.py declares the limits)."""

from __future__ import annotations

import contextlib
import json
import os
import sys

from ploc.reference.spec.config import Config
from ploc.reference.spec.schema import config as schema

AUTO = "auto"  # an option's value that leaves the field to the build plan (reference/tools/plan.py)


def add_build_options(p) -> None:
    """The scene, the execution, and one option per Config field, from the table (schema/config.py)."""
    from ploc.reference.tools import executions

    p.add_argument("scene", help="builtin:NAME[:k=v,...] or a mesh / .npy file (see `ploc scenes`)")
    p.add_argument("--impl", default="auto", choices=["auto", *executions.names(kind=None)],
                   help="which execution builds the tree (default: auto, the fastest available)")
    for field in schema.FIELDS:
        _add_config_option(p, field)


def _add_config_option(p, field: schema.Field) -> None:
    default = "1" if field.kind == "leaves" else field.default
    shown = str(default).lower() if field.kind == "bool" else default
    help = f"{field.help} (default {shown})"
    if field.auto:
        help = f"{field.help}; auto: {field.auto} (default {shown})"
    kwargs: dict = {"dest": field.name, "help": help, "default": default}
    if field.kind in ("enum", "choice"):
        kwargs["choices"] = [*map(str, field.choices), *([AUTO] if field.auto else [])]
        kwargs["default"] = str(default)
    elif field.kind == "int":
        kwargs["type"] = int
    elif field.kind == "float32":
        kwargs["type"] = float
    elif field.kind == "bool":
        import argparse

        kwargs["action"] = argparse.BooleanOptionalAction
    p.add_argument(*field.cli_options, **kwargs)


def config_from(args) -> Config:
    """The Config the options give; a field set to `auto` keeps its default (see auto_from). A value
    the table refuses is named by its option: "--leaves: leaves must be ..."."""
    from ploc.reference.spec.errors import ConfigError

    values = {}
    for field in schema.FIELDS:
        value = getattr(args, field.name)
        if value == AUTO and field.auto:
            value = field.default
        elif field.kind == "choice":
            value = int(value)
        values[field.name] = value
    try:
        return Config(**values)
    except ConfigError as error:
        field = next((f for f in schema.FIELDS if str(error) == f.refusal(values[f.name])), None)
        if field is None:
            raise
        raise ConfigError(f"{field.cli_options[0]}: {error}") from None


def auto_from(args) -> tuple[str, ...]:
    """The Config fields left to the build plan (`auto` on the command line)."""
    return tuple(f.name for f in schema.FIELDS if f.auto and getattr(args, f.name) == AUTO)


def check_outputs(*paths_and_options, inputs=()) -> None:
    """Check each given (path, option) output before any work: a file name, not a folder or a
    special file, not one of `inputs`, no two options naming the same file (files.check_output_path)."""
    from ploc.reference.io.files import check_output_path, note_input
    from ploc.reference.spec.errors import PlocError

    for path in inputs:
        if path:
            note_input(path)
    seen = {}
    for path, option in paths_and_options:
        if path is None:
            continue
        check_output_path(path, f"{option} file")
        key = os.path.abspath(path)
        if key in seen:
            raise PlocError(f"{path}: named by both {seen[key]} and {option}; give two different files")
        seen[key] = option


def check_source_file(path: str) -> None:
    """A learner's Python file through the reading boundary: a regular file of bounded size, UTF-8."""
    from ploc.reference.io.limits import MAX_SOURCE_BYTES
    from ploc.reference.io.files import regular_input
    from ploc.reference.spec.errors import PlocError

    file = regular_input(path, PlocError, "Python file")
    MAX_SOURCE_BYTES.check(file.stat().st_size, path, "file size", PlocError)
    try:
        file.read_bytes().decode("utf-8")
    except UnicodeDecodeError as e:
        raise PlocError(f"{path}: not UTF-8 text (byte {e.start}); save the file as UTF-8") from None


def check_scene_arg(scene: str) -> None:
    from ploc.reference.spec.errors import SceneError

    if not scene.strip():
        raise SceneError(f"{scene!r}: empty scene name (give builtin:NAME, shared:NAME or a file)")


def check_paper_ties(scene, config) -> None:
    """--ties paper merges one pair per iteration among identical primitives (docs/design.md §2):
    n copies take n - 1 iterations, so time and trace grow as n^2. MAX_PAPER_TIES bounds n."""
    if config.ties != "paper" or len(scene) < 2:
        return
    import numpy as np

    from ploc.reference.io.limits import MAX_PAPER_TIES
    from ploc.reference.spec.errors import ConfigError

    limit = MAX_PAPER_TIES.value
    if len(scene) <= limit:
        return
    largest = largest_group_of_identical(scene.boxes)
    if largest > limit:
        raise ConfigError(f"{scene.name}: --ties paper on {largest} identical primitives takes {largest - 1} "
                          f"iterations (quadratic time and trace); the limit is {limit} (set "
                          f"${MAX_PAPER_TIES.name} to allow more, or use --ties robust)")
    from ploc.reference.tools.ties import paper_tie_iterations

    found = paper_tie_iterations(scene.boxes, config, limit)  # equal distances: evenly spaced boxes
    if found is not None:
        k, chain, iterations = found
        raise ConfigError(f"{scene.name}: --ties paper: at iteration {k}, equal distances chain {chain} nearest "
                          f"neighbours, which can take {iterations} iterations (quadratic time and trace); the "
                          f"limit is {limit} (set ${MAX_PAPER_TIES.name} to allow more, or use --ties robust)")


def largest_group_of_identical(boxes) -> int:
    """Size of the largest set of bit-identical boxes: a 64-bit hash per box sorted (a few seconds
    for 10 million), the winning group then checked exactly (a collision falls back to sorting rows)."""
    import numpy as np

    words = np.ascontiguousarray(boxes).reshape(len(boxes), 6).view(np.uint32).astype(np.uint64)
    with np.errstate(over="ignore"):
        h = np.zeros(len(boxes), np.uint64)
        for k in range(6):
            h = (h ^ words[:, k]) * np.uint64(0x100000001B3)  # FNV-1a over the six words
    keys, first, counts = np.unique(h, return_index=True, return_counts=True)
    top = int(np.argmax(counts))
    members = words[h == keys[top]]
    if np.all(members == words[first[top]]):
        return int(counts[top])
    rows = words.view(np.dtype((np.void, 48))).ravel()
    return int(np.unique(rows, return_counts=True)[1].max())


def check_paper_ties_spec(spec: str, args) -> None:
    """The same limit from a built-in scene's parameters, before the scene is generated."""
    from ploc.reference.tools.scenes.builtin import identical_primitives

    if getattr(args, "ties", None) != "paper":
        return
    count = identical_primitives(spec)
    if count is not None:
        from ploc.reference.io.limits import MAX_PAPER_TIES
        from ploc.reference.spec.errors import ConfigError

        limit = MAX_PAPER_TIES.value
        if count > limit:
            raise ConfigError(f"{spec}: --ties paper on {count} identical primitives takes {count - 1} "
                              f"iterations (quadratic time and trace); the limit is {limit} (set "
                              f"${MAX_PAPER_TIES.name} to allow more, or use --ties robust)")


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
