"""`ploc view`, `ploc animate`, `ploc render` and `ploc rerun`: the visualizers on a trace file.

They read a trace (`ploc trace ... -o run.trace`, or any execution's) and never re-run the build.
`view` opens a window that steps through the run (or, with --save, writes one step as a PNG,
which works without a display); `animate` writes a GIF or MP4 of the steps; `render` draws the
3D panels with pyvista (offscreen to a PNG with -o, else a window); `rerun` writes a recording.
"""

from __future__ import annotations

import sys

from ploc.reference.spec.errors import PlocError
from ploc.reference.spec.trace import Trace
from ploc.reference.cli.common import check_outputs, emit_json
from ploc.reference.io import load_trace

AXES = {"xy": (0, 1), "xz": (0, 2), "yz": (1, 2)}
DPI_RANGE = (10, 600)  # 600 dpi frames of the default figure are 2760 x 3360 pixels, 37 MB each


def _add_common(p) -> None:
    p.add_argument("trace", help="a trace file (ploc trace SCENE -o FILE.trace)")
    p.add_argument("--views", default=None,
                   help="comma-separated views: scene, codes, zorder, curve, window, candidates, arrows, merges, "
                        "compaction, tree, collapse, costs, step (default scene,step,window)")
    p.add_argument("--axes", choices=sorted(AXES),
                   help="projection of the 2D views (default xy, unless the scene is flat along x or y)")
    p.add_argument("--cluster", type=int,
                   help="slot whose window the window, candidates and scene views show (default: the middle one)")
    p.add_argument("--primitive", type=int, help="primitive whose Morton code the codes view spells out "
                                                 "(default: the middle one in sorted order)")
    p.add_argument("--heights", choices=["iteration", "area"],
                   help="tree view: nodes at the iteration that made them (default) or at SA / SA(root)")


def register(sub) -> None:
    v = sub.add_parser("view", help="step through a trace in a window (keys, slider, jump box)")
    _add_common(v)
    v.add_argument("--step", default="0",
                   help="first step: an index, or morton_codes, sort, collapse, NAME:K (e.g. mutual_merges:3 or "
                        "nearest_neighbours:0; the short names morton, search, merge work too) (default 0)")
    v.add_argument("--save", metavar="PNG", help="write the window at --step to a PNG instead of opening it")
    v.add_argument("--3d", dest="three_d", action="store_true",
                   help="PLOC in 3D with pyvista: the Morton curve, the clusters growing, the tree's boxes (--step "
                        "curve, clusters:K or boxes:D; ← → and a slider step)")
    v.set_defaults(run=run_view)

    a = sub.add_parser("animate", help="write a GIF or MP4 with one frame per step")
    _add_common(a)
    a.add_argument("--output", "-o", required=True, help="FILE.gif or FILE.mp4")
    a.add_argument("--fps", type=float, default=2.0, help="frames per second (default 2)")
    a.add_argument("--max-frames", type=int, default=120,
                   help="at most this many frames, evenly spaced over the steps (default 120)")
    a.add_argument("--detail", type=int, metavar="D",
                   help="every step of the first D iterations, then one frame per later iteration")
    a.add_argument("--dpi", type=int, default=80, help="resolution of the frames (default 80)")
    a.add_argument("--json", action="store_true")
    a.set_defaults(run=run_animate)

    r = sub.add_parser("render", help="3D pictures with pyvista: clusters, BVH boxes at a depth, leaves")
    r.add_argument("trace")
    r.add_argument("--output", "-o", help="write a PNG offscreen (no display needed); without it, open a window")
    r.add_argument("--panels", default="clusters,boxes,leaves", help="any of clusters, boxes, leaves (default all)")
    r.add_argument("--iteration", type=int, help="iteration whose clusters colour the mesh (default: the middle)")
    r.add_argument("--depth", type=int, help="depth of the BVH boxes (default 6)")
    r.add_argument("--tree", choices=["binary", "bvh"], default="binary",
                   help="boxes of the binary tree or of the final (collapsed) BVH (default binary)")
    r.add_argument("--json", action="store_true")
    r.set_defaults(run=run_render)

    e = sub.add_parser("rerun", help="export a trace to a rerun recording (needs the optional rerun-sdk)")
    e.add_argument("trace")
    e.add_argument("--output", "-o", required=True, help="FILE.rrd")
    e.add_argument("--json", action="store_true")
    e.set_defaults(run=run_rerun)


def _options(args) -> dict:
    return {"axes": AXES[args.axes] if args.axes else None, "cluster": args.cluster, "primitive": args.primitive,
            "heights": args.heights}


def _load_finite(path):
    """The trace, its boxes, distances and Morton frame checked finite: the pictures divide by their
    extents, and a damaged file must be named, not drawn as nothing or fail inside matplotlib."""
    import numpy as np

    from ploc.reference.io.foreign import absent, load_any_trace

    trace = load_any_trace(path)  # another implementation's trace may lack some arrays: derived or filled
    if absent(trace):
        print(f"{path}: absent from the trace, shown as placeholders or derived from nn: {', '.join(absent(trace))}",
              file=sys.stderr)
    for name, array in sorted(trace.arrays.items()):
        shown = name.endswith(("/lo", "/hi")) or name.startswith(("scene/", "morton/frame")) or name == "iterations/distance"
        if shown and array.dtype.kind == "f" and not np.isfinite(array).all():
            where = np.unravel_index(int(np.argmax(~np.isfinite(array).reshape(-1))), array.shape)
            raise PlocError(f"{path}: {name}{list(map(int, where))} is {array[where]}: a trace's boxes, distances and "
                            f"Morton frame are finite (the file is damaged)")
    return trace


def _check_slots(trace, args, step) -> None:
    """--cluster and --primitive name a slot or a primitive that exists, at the step shown."""
    from ploc.viz.steps import iteration_shown, parse, steps
    from ploc.viz.tracedata import data

    n = trace.primitives
    for option, value in (("--primitive", args.primitive), ("--cluster", args.cluster)):
        if value is not None and not 0 <= value < n:
            raise PlocError(f"{option} {value} is out of range: {args.trace} has {n} primitives (0 .. {n - 1})")
    if args.cluster is None or step is None:  # an animation's later frames fall back to the middle slot
        return
    shown = steps(trace)[step] if isinstance(step, int) else parse(step)
    k = iteration_shown(trace, shown)
    if k is not None and args.cluster >= (count := len(data(trace).clusters(k))):
        raise PlocError(f"--cluster {args.cluster} is out of range at step {args.step}: iteration {k} has "
                        f"{count} clusters (0 .. {count - 1})")


def run_view(args) -> int:
    from ploc.viz import views as viewlib
    from ploc.viz.stepper import INTERACTIVE_VIEWS, Stepper

    check_outputs((args.save, "--save"), inputs=[args.trace])
    trace = _load_finite(args.trace)
    if args.three_d:
        return _view_3d(trace, args)
    views = viewlib.parse_views(args.views) if args.views else INTERACTIVE_VIEWS
    step = int(args.step) if args.step.isdigit() else args.step
    if isinstance(step, int):
        from ploc.viz.steps import steps as trace_steps

        count = len(trace_steps(trace))
        if step >= count:
            raise PlocError(f"--step {step} is out of range: {args.trace} has steps 0 .. {count - 1}")
    _check_slots(trace, args, step)
    if args.save:
        stepper = Stepper(trace, views=views, controls=False, step=step, **_options(args))
        from ploc.reference.io.files import atomic_path
        with atomic_path(args.save) as tmp:
            stepper.fig.savefig(tmp, dpi=100, format="png")
        print(f"wrote {args.save}  ({stepper.title.splitlines()[0]})")
        return 0
    import matplotlib

    from ploc.viz.notebook import live_backend

    if matplotlib.get_backend().lower() == "agg" or not live_backend():
        raise PlocError("ploc view needs a display for its window ($DISPLAY is unset or matplotlib has no GUI "
                        "backend): use --save FILE.png, ploc animate, or viz.view(trace) in Jupyter")
    import matplotlib.pyplot as plt

    width, height = viewlib.figure_size(len(views), views)
    fig = plt.figure(figsize=(width, height + 0.6))
    stepper = Stepper(trace, fig=fig, views=views, step=step, **_options(args))
    fig._ploc_stepper = stepper  # the figure keeps its controller alive while the window is open
    plt.show()
    return 0


def _view_3d(trace, args) -> int:
    """`ploc view --3d`: viz/stepper3d.py's frames, in a window or (--save) one of them as a PNG."""
    from ploc.viz import stepper3d

    if args.views:
        raise PlocError("--views does not apply to --3d (its frames are the curve, the clusters and the boxes)")
    start = None if args.step == "0" else stepper3d.parse_frame(args.step, trace)
    if args.save:
        done = stepper3d.save_png(trace, start or stepper3d.frames(trace)[0], args.save)
        print(f"wrote {args.save}  ({done['label']})")
        return 0
    stepper3d.show(trace, start)
    return 0


def run_animate(args) -> int:
    from ploc.viz import views as viewlib
    from ploc.viz.animate import animate

    check_outputs((args.output, "--output"), inputs=[args.trace])
    if not DPI_RANGE[0] <= args.dpi <= DPI_RANGE[1]:  # memory grows as dpi^2: bounded before any figure
        raise PlocError(f"--dpi must be in {DPI_RANGE[0]} .. {DPI_RANGE[1]}, got {args.dpi}")
    trace = _load_finite(args.trace)
    _check_slots(trace, args, None)
    views = viewlib.parse_views(args.views) if args.views else viewlib.DEFAULT_VIEWS
    report = animate(trace, args.output, views=views, fps=args.fps, max_frames=args.max_frames, dpi=args.dpi,
                     detail=args.detail, **_options(args))
    if args.json:
        emit_json(report)
    else:
        print(f"wrote {report['path']}  ({report['frames']} frames at {report['fps']:g} fps, "
              f"{report['size'][0]}x{report['size'][1]}, views {', '.join(views)})")
    return 0


def run_render(args) -> int:
    from ploc.viz import pyvista3d

    check_outputs((args.output, "--output"), inputs=[args.trace])
    trace = _load_finite(args.trace)
    # Checked here, before pyvista starts a render window (seconds), as the 3D module checks them too.
    if args.iteration is not None and not 0 <= args.iteration < max(trace.iterations, 1):
        raise PlocError(f"iteration {args.iteration} is out of range: the trace has {trace.iterations} "
                        f"(0 .. {trace.iterations - 1})")
    if args.depth is not None and args.depth < 0:
        raise PlocError(f"depth {args.depth} is out of range: depths start at 0 (the root)")
    panels = tuple(p.strip() for p in args.panels.split(","))
    if args.output:
        report = pyvista3d.render_png(trace, args.output, panels, args.iteration, args.depth, args.tree)
    else:
        report = {"panels": pyvista3d.show(trace, panels, args.iteration, args.depth, args.tree)}
    if args.json:
        emit_json(report)
    elif args.output:
        print(f"wrote {report['path']}  ({', '.join(p['panel'] for p in report['panels'])})")
    return 0


def run_rerun(args) -> int:
    from ploc.viz.rerun_export import export

    check_outputs((args.output, "--output"), inputs=[args.trace])
    report = export(load_trace(args.trace), args.output)
    if args.json:
        emit_json(report)
    else:
        print(f"wrote {report['path']}  ({report['steps']} steps; open it with: rerun {report['path']})")
    return 0
