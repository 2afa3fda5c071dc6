"""`ploc bench`: run time against error for PLOC, its baselines and Embree (reference/tools/bench/).

    ploc bench                      every built-in triangle scene of the default set and every shared scene
    ploc bench --quick              a smoke run: one or two small scenes, two radii, one repeat
    ploc bench teapot.npy --radii 4,14,50 --repeats 5 --out out/bench

Prints a table per scene, writes bench.json and the plots into --out, and exits 1 if any tree is
invalid, differs from the reference where it must not, or disagrees with Embree on any ray.
"""

from __future__ import annotations

import sys
from pathlib import Path

from rich.console import Console

from ploc.reference.spec.errors import ConfigError

DEFAULT_BUILTINS = ("builtin:city", "builtin:room", "builtin:airplane")
QUICK_SCENES = ("builtin:city",)
QUICK_SHARED = ("teapot",)


def register(sub) -> None:
    p = sub.add_parser("bench", help="benchmark build time against SAH and ray cost (PLOC, baselines, Embree)")
    p.add_argument("scenes", nargs="*", help="scenes (builtin:NAME or files); default: built-ins and ../shared/scenes")
    p.add_argument("--quick", action="store_true", help="a few-minute smoke run (small scenes, radii 1 and 14, 1 repeat)")
    p.add_argument("--repeats", type=int, help="builds per method; the median is reported (default 3, quick 1)")
    p.add_argument("--radii", help="comma-separated PLOC radii (default 1,2,4,8,14,25,50,100)")
    p.add_argument("--sah", default="3,2", help="SAH constants c_T,c_I (default 3,2 as in the paper)")
    p.add_argument("--embree-threads", type=int, default=0, help="Embree's threads (default 0: every core)")
    p.add_argument("--out", default="out/bench", help="folder for bench.json and the plots (default out/bench)")
    p.add_argument("--no-plots", action="store_true", help="skip the matplotlib plots")
    p.add_argument("--json", action="store_true", help="print the JSON document instead of the tables")
    p.add_argument("--markdown", help="also write the tables as Markdown to this file (for docs/benchmarks.md)")
    p.add_argument("--from-json", help="re-render the tables, plots and Markdown of an earlier bench.json; run nothing")
    p.add_argument("--impl", action="append", metavar="NAME",
                   help="only the methods of these registered executions or baselines (repeatable), e.g. "
                        "--impl native --impl lbvh-native; with --paper-scale, the baselines beside PLOC")
    p.add_argument("--paper-scale", action="store_true",
                   help="the PLOC paper's figures at its scale (tools/bench/paper_scale.py): SAH cost, build time "
                        "and time to image against r on tiled meshes of about 5M and 12M triangles; scenes are "
                        "SHARED_NAME:TILES (default dragon_res2:25 igea:47); --out default out/paper-scale")
    p.set_defaults(run=run_bench)


def default_scenes(quick: bool) -> list[str]:
    from ploc.reference.tools.scenes import shared_scene_paths

    shared = shared_scene_paths()
    if quick:
        return [*QUICK_SCENES, *[str(p) for p in shared if p.stem in QUICK_SHARED]]
    return [*DEFAULT_BUILTINS, *[str(p) for p in shared]]


def run_bench(args) -> int:
    import os

    # Before the native build's OpenMP runtime loads (it reads this once): on a shared 2-core
    # machine, threads that spin while they wait at a barrier were measured to make a 20 ms
    # build take over a second. Passive waiting is the fair setting here; machine.py records it.
    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
    from ploc.reference.tools.bench import engine, machine, methods, plots, report
    from ploc.reference.tools.bench.image import image_width
    from ploc.reference.tools.metrics.sah import parse_constants
    from ploc.reference.tools.scenes import load_scene
    from ploc.reference.cli.common import emit_json

    if args.paper_scale:
        return run_paper_scale(args)
    if args.embree_threads < 0:
        raise ConfigError(f"--embree-threads must be >= 0 (0: every core), got {args.embree_threads}")
    repeats = args.repeats if args.repeats is not None else (1 if args.quick else 3)
    if repeats < 1:
        raise ConfigError(f"--repeats must be at least 1, got {repeats}")
    radii = None
    if args.radii:
        try:
            radii = [int(r) for r in args.radii.split(",")]
        except ValueError:
            raise ConfigError(f"--radii must be comma-separated integers, got {args.radii!r}") from None
        if any(r < 1 for r in radii):
            raise ConfigError(f"--radii must be >= 1, got {args.radii!r}")
    sah = parse_constants(args.sah)
    from ploc.reference.cli.common import check_outputs

    check_outputs((args.markdown, "--markdown"))
    out = Path(args.out)
    if args.from_json:
        doc = read_bench_json(args.from_json)
        info, rows, unavailable, json_path = doc["machine"], doc["results"], doc["unavailable"], Path(args.from_json)
        check_renders(args.from_json, rows, info, report)
    else:
        scenes = [load_scene(s) for s in (args.scenes or default_scenes(args.quick))]
        settings = engine.Settings(repeats=repeats, rays="quick" if args.quick else "bench",
                                   image_width=image_width(args.quick), window_samples=64 if args.quick else 128,
                                   embree_threads=args.embree_threads, sah=sah)
        method_list = methods.method_list(args.quick, radii, sah)
        if args.impl:
            method_list = [m for m in method_list if m.impl in _known_impls(args.impl)]
        info = machine.describe(args.embree_threads)
        rows = _run_with_progress(engine, scenes, method_list, settings, Console(stderr=True))
        unavailable = methods.unavailable_executions()
        json_path = report.write_json(out / "bench.json", info, settings.to_json(), rows, unavailable)
    try:
        pictures = [] if args.no_plots else plots.write_plots(rows, info, out)
    except RENDER_ERRORS as e:
        if not args.from_json:
            raise
        raise ConfigError(f"{args.from_json}: the results cannot be plotted ({type(e).__name__}: {e}); "
                          f"--no-plots skips the plots") from None
    if args.markdown:
        from ploc.reference.io.files import atomic_path
        with atomic_path(args.markdown) as tmp:
            tmp.write_text(report.markdown(rows, info) + "\n")
    if args.json:
        emit_json({"json": str(json_path), "plots": [str(p) for p in pictures], "failures": report.failures(rows),
                   "results": rows})
    else:
        stdout = Console() if sys.stdout.isatty() else Console(width=160)  # a file gets whole rows
        for table in report.tables(rows, info):
            stdout.print(table)
        for name, reason in unavailable.items():
            stdout.print(f"not measured: {name}: {reason}", highlight=False)
        stdout.print(f"wrote {json_path}" + "".join(f"\nwrote {p}" for p in pictures), highlight=False)
    problems = report.failures(rows)
    for line in problems:
        print(f"ploc bench: check failed: {line}", file=sys.stderr)
    return 1 if problems else 0


def _known_impls(names: list[str]) -> list[str]:
    from ploc.reference.tools import executions

    for name in names:
        executions.get(name)  # a ConfigError naming the registered ones
    return names


def run_paper_scale(args) -> int:
    """`ploc bench --paper-scale`: one run, tables on stdout, paper_scale.json and the plots in --out."""
    import os
    import time

    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")  # as run_bench: before OpenMP loads
    from ploc.reference.cli.common import check_outputs
    from ploc.reference.tools.bench import machine, paper_scale
    from ploc.reference.tools.metrics.sah import parse_constants

    repeats = args.repeats if args.repeats is not None else 3
    if repeats < 1:
        raise ConfigError(f"--repeats must be at least 1, got {repeats}")
    try:
        radii = [int(r) for r in args.radii.split(",")] if args.radii else list(paper_scale.RADII)
    except ValueError:
        raise ConfigError(f"--radii must be comma-separated integers, got {args.radii!r}") from None
    if any(r < 1 for r in radii):
        raise ConfigError(f"--radii must be >= 1, got {args.radii!r}")
    baselines = paper_scale.BASELINES
    if args.impl:
        _known_impls(args.impl)
        baselines = tuple(b for b in baselines if b[1] in args.impl)
    check_outputs((args.markdown, "--markdown"))
    out = Path(args.out if args.out != "out/bench" else "out/paper-scale")
    if args.from_json:  # tables and plots again, with the model applied again; nothing measured
        doc = paper_scale.read_json(args.from_json)
        return _paper_scale_outputs(args, paper_scale, out, doc["machine"], doc["settings"],
                                    paper_scale.remodel(doc["results"]), write=False)
    specs = [paper_scale.parse_scene(s) for s in args.scenes] if args.scenes else list(paper_scale.SCENES)
    method_list = paper_scale.method_list(radii, baselines, parse_constants(args.sah))
    missing = paper_scale.unavailable(method_list)
    if missing:
        raise ConfigError("paper-scale methods not available here: " + "; ".join(f"{k}: {v}" for k, v in missing.items()))
    info = machine.describe(args.embree_threads)
    rows = []
    console = Console(stderr=True)
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                  console=console, disable=not console.is_terminal) as bar:
        task = bar.add_task("paper scale", total=len(specs) * len(method_list))
        for name, copies in specs:
            bar.update(task, description=f"tiling {name} x{copies}")
            scene = paper_scale.tiled_scene(name, copies)

            def progress(scene, method):
                bar.update(task, description=f"{scene.name}: {method.label}")
                if not console.is_terminal:  # a log file gets one line per method
                    console.print(f"{time.strftime('%H:%M:%S')} {scene.name}: {method.label}", highlight=False)

            rows += paper_scale.measure_scene(scene, method_list, repeats, progress)
            bar.advance(task, len(method_list))
            del scene
    settings = {"repeats": repeats, "radii": radii, "scenes": [f"{n}:{c}" for n, c in specs],
                "frame": list(paper_scale.FRAME), "sample_width": paper_scale.SAMPLE_WIDTH,
                "sah_constants": list(parse_constants(args.sah))}
    return _paper_scale_outputs(args, paper_scale, out, info, settings, rows, write=True)


def _paper_scale_outputs(args, paper_scale, out, info, settings, rows, write: bool) -> int:
    written = [paper_scale.write_json(out / "paper_scale.json", info, settings, rows, {})] if write else []
    written += [] if args.no_plots else paper_scale.write_plots(rows, info, out)
    table = paper_scale.markdown(rows)
    if args.markdown:
        from ploc.reference.io.files import atomic_path
        with atomic_path(args.markdown) as tmp:
            tmp.write_text(table + "\n")
    print(table)
    print("\n".join(f"wrote {p}" for p in written))
    problems = paper_scale.failures(rows)
    for line in problems:
        print(f"ploc bench: check failed: {line}", file=sys.stderr)
    return 1 if problems else 0


def read_bench_json(path) -> dict:
    """A bench.json through the reading boundary (size, nesting) and checked against the fields the
    tables and plots use, so a hand-edited or foreign file is one clear error, not a crash."""
    from ploc.reference.io.files import json_kind, read_json
    from ploc.reference.spec.errors import TraceError
    from ploc.reference.tools.bench import plots, report

    doc = read_json(path, TraceError)

    def fail(text):
        raise TraceError(f"{path}: {text}")

    if not isinstance(doc, dict):
        fail(f"a bench JSON file holds an object, not {json_kind(doc)}")
    if doc.get("format") != report.FORMAT or type(doc.get("version")) is not int or not 1 <= doc["version"] <= report.VERSION:
        fail(f"not a {report.FORMAT} version {report.VERSION} file")
    for key, kind in (("machine", dict), ("unavailable", dict), ("results", list)):
        if not isinstance(doc.get(key), kind):
            fail(f"'{key}' is not a {kind.__name__}")
    number = (int, float)
    for i, row in enumerate(doc["results"]):
        if not isinstance(row, dict):
            fail(f"results[{i}] is not an object")
        for key, kinds in (("scene", str), ("method", str), ("key", str), ("family", str)):
            if not isinstance(row.get(key), kinds):
                fail(f"results[{i}] '{key}' is {row.get(key)!r}, expected a string")
        if row["family"] not in plots.STYLE:
            fail(f"results[{i}] family {row['family']!r} is not one of {', '.join(plots.STYLE)}")
        if not (row.get("leaves") is None or isinstance(row.get("leaves"), str)):
            fail(f"results[{i}] 'leaves' is {row['leaves']!r}, expected a string or null")
        for key in ("build_seconds", "sah_cost", "radius"):
            if key in row and row[key] is not None and (type(row[key]) is bool or not isinstance(row[key], number)):
                fail(f"results[{i}] '{key}' is {row[key]!r}, expected a number")
        for key in ("ray_cost", "time_to_image"):
            if key in row and not isinstance(row[key], dict):
                fail(f"results[{i}] '{key}' is not an object")
    return doc


# What a table, the Markdown or a plot raises on a row with a missing or wrongly typed field.
RENDER_ERRORS = (KeyError, TypeError, ValueError, AttributeError, IndexError, ZeroDivisionError, OverflowError)


def check_renders(path, rows: list, info: dict, report) -> None:
    """Render a foreign bench.json in memory first (tables, Markdown, failures), so a
    row that passes the field checks but cannot be shown is one error naming the row, before any
    file is written. A row is blamed by rendering it alone; else the machine description is."""
    from ploc.reference.spec.errors import TraceError

    def renders(chosen: list) -> str | None:
        try:
            report.tables(chosen, info)
            report.markdown(chosen, info)
            report.failures(chosen)
        except RENDER_ERRORS as e:
            return f"{type(e).__name__}: {e}"
        return None

    problem = renders(rows)
    if problem is None:
        return
    for i, row in enumerate(rows):
        alone = renders([row])
        if alone is not None:
            raise TraceError(f"{path}: results[{i}] cannot be shown ({alone}): a field is missing or of the "
                             f"wrong type")
    raise TraceError(f"{path}: the results cannot be shown ({problem}): 'machine' or a row is incomplete")


def _run_with_progress(engine, scenes, method_list, settings, console):
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    total = len(scenes) * len(method_list)
    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                  console=console, transient=True, disable=not console.is_terminal) as bar:
        task = bar.add_task("bench", total=total)
        started = []

        def progress(scene, method):
            if started:
                bar.advance(task)
            started.append(1)
            bar.update(task, description=f"{Path(scene.name).name[:24]:24} {method.key[:34]:34}")

        rows = engine.run(scenes, method_list, settings, progress)
        bar.advance(task)
    return rows
