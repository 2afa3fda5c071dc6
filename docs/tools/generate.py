"""The docs build step: figures, animations and lesson outputs made from real runs.

Writes into docs/generated/ (gitignored), which the pages link to:

    lessons/NN.txt     what `ploc lesson run N` printed during this build (the pages include it)
    figures/*.png      views of real traces (ploc.viz.views.save_step) and plots of measured numbers
    steppers/NAME/     the frames of a stepper, and NAME.txt / NAME.top.txt / NAME.html to show them
                       (docs/tools/stepper.py: previous, play/pause, next, slider, label, keys)
    STAMP              the list of files written; mkdocs refuses to build without it

Every picture is drawn from a trace recorded here by the reference, or from numbers a lesson's
code measured here, never from stored data; so the site shows what the code does today. Each
file is written to a temporary name and renamed. Run: .venv/bin/python docs/tools/generate.py
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import io
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
for path in (ROOT, Path(__file__).resolve().parent):  # the repository, and stepper.py beside this file
    if str(path) not in sys.path:
        sys.path.insert(0, str(path))

import matplotlib  # noqa: E402

matplotlib.use("Agg")

from matplotlib.figure import Figure  # noqa: E402

import ploc.lessons  # noqa: E402
from ploc.reference import Config, load_scene
from ploc.reference import build
from ploc.reference.io.files import atomic_path
DEFAULT_OUT = ROOT / "docs" / "generated"


def traced(spec: str, **config):
    return build(load_scene(spec), Config(**config), impl="vectorized", record=True).trace


def save(fig: Figure, path: Path, dpi: int = 110) -> Path:
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi, format="png")
    return path


# ---------------------------------------------------------------------------------------------
# Lesson outputs

@functools.cache
def lesson_code(number: int):
    """Each lesson's code.py, loaded once: its printed output and the plots share its measurements."""
    return ploc.lessons.load_code(number)


def lesson_outputs(out: Path) -> list[Path]:
    """What each lesson's main() prints: the same as `ploc lesson run N`."""
    written = []
    for lesson in ploc.lessons.LESSONS:
        buffer = io.StringIO()
        folder = ROOT / "build" / "docs-lessons"  # what a lesson's code leaves behind (lesson 8's traces)
        folder.mkdir(parents=True, exist_ok=True)
        here = os.getcwd()
        try:
            os.chdir(folder)
            with contextlib.redirect_stdout(buffer):
                lesson_code(lesson.number).main()
        finally:
            os.chdir(here)
        path = out / "lessons" / f"{lesson.number:02d}.txt"
        with atomic_path(path) as tmp:
            tmp.write_text(buffer.getvalue())
        written.append(path)
    written += checker_reports(out)
    return written


def checker_reports(out: Path) -> list[Path]:
    """What `ploc lesson check N FILE` prints for each deliberately wrong solution."""
    from ploc.lessons.checker.judge import check

    written = []
    for lesson in ploc.lessons.LESSONS:
        if lesson.exercise is None or lesson.exercise.quoted_wrong is None:
            continue
        wrong = ploc.lessons.ROOT / "solutions" / "wrong" / lesson.exercise.quoted_wrong  # the one its page quotes
        # Its picture beside the report, named by a path that is the same on every build.
        picture = out / "lessons" / f"check-{lesson.number:02d}-wrong.png"
        shown = Path(os.path.relpath(picture, ROOT)) if picture.is_relative_to(ROOT) else picture
        report = check(lesson.number, wrong.relative_to(ROOT), figure=ROOT / shown).report().replace(
            str(ROOT / shown), str(shown))
        path = out / "lessons" / f"check-{lesson.number:02d}-wrong.txt"
        with atomic_path(path) as tmp:
            tmp.write_text(report + "\n")
        written.append(path)
    return written


# ---------------------------------------------------------------------------------------------
# Views of real traces (the viz package), and the animations

def trace_views(out: Path) -> list[Path]:
    """Stills of single steps (figures/*.png) and the steppers (steppers/NAME*, docs/tools/stepper.py),
    all from traces recorded here. (No GIFs: the pages step through frames instead; `ploc animate`
    still writes GIF and MP4 for other uses, and its own tests keep it working.)"""
    from ploc.viz.steps import Step, describe, steps

    import stepper

    fig_dir = out / "figures"
    for stale in fig_dir.glob("*.gif"):  # left by an older build step; the site would still ship them
        stale.unlink()
    teaching = traced("builtin:teaching", radius=3)
    teaching_adaptive = traced("builtin:teaching", radius=3, leaves="adaptive")
    written = []
    for name, trace, step, views, options in (
        ("morton-teaching", teaching, Step("morton_codes", None), ("zorder", "codes"), {}),
        ("search-teaching", teaching, Step("nearest_neighbours", 0), ("scene", "candidates", "window"),
         {"cluster": 21}),
        ("window-teaching", teaching, Step("nearest_neighbours", 0), ("window",), {"cluster": 21}),
        ("neighbours-teaching", teaching, Step("nearest_neighbours", 0), ("arrows",), {}),
        ("merges-teaching", teaching, Step("mutual_merges", 0), ("merges",), {}),
        ("compaction-teaching", teaching, Step("compaction", 0), ("compaction",), {}),
        ("tree-teaching", teaching, Step("mutual_merges", 4), ("scene", "tree"), {"mark": False}),
        ("collapse-teaching", teaching_adaptive, Step("collapse", None), ("scene", "costs"), {}),
        ("collapse-tree-teaching", teaching_adaptive, Step("collapse", None), ("collapse",), {}),
    ):
        written.append(stepper.save_picture(fig_dir / f"{name}.png", trace, step, views, **options))

    def label(trace, step, extra: str = "") -> str:
        return f"{step} · {describe(trace, step)}{extra}"

    # The whole build, step by step: the scene, the step's own view, and the array strip.
    frames = [stepper.Frame(teaching_adaptive, s, label(teaching_adaptive, s)) for s in steps(teaching_adaptive)]
    written += stepper.write(out, "ploc-teaching", frames, caption="PLOC on builtin:teaching (r = 3), every step")
    # The window of every slot of iteration 0 in turn: the bracket clipped at both ends, the arcs.
    it0 = teaching.iteration(0)
    c0 = len(it0["nn"])
    slots = sorted({*range(4), *range(6, c0 - 4, 3), *range(c0 - 4, c0)})  # both clipped ends, and a sweep between
    frames = [stepper.Frame(teaching, Step("nearest_neighbours", 0),
                            f"iteration 0, slot {i}: window {max(0, i - 3)}..{min(len(it0['nn']) - 1, i + 3)}, "
                            f"nearest neighbour {int(it0['nn'][i])}"
                            + (" (mutual: they merge)" if it0["nn"][it0["nn"][i]] == i else ""),
                            ("scene", "window"), {"cluster": i}) for i in slots]
    written += stepper.write(out, "window-teaching", frames, fps=2,
                             caption="The window of one slot after another, iteration 0")
    # The tree growing, one iteration of merges at a time.
    tree_steps = [Step("sort", None)] + [Step("mutual_merges", k) for k in range(teaching.iterations)]
    frames = [stepper.Frame(teaching, s, label(teaching, s), ("scene", "tree"), {"mark": False}) for s in tree_steps]
    written += stepper.write(out, "tree-teaching", frames, fps=1, caption="The tree PLOC grows, iteration by iteration")
    # Twelve copies of one triangle under each tie rule: every copy is a slot of the strip.
    for ties in ("paper", "robust"):
        copies = traced("builtin:copies:n=12", radius=2, ties=ties)
        shown = [s for s in steps(copies) if s.name == "nearest_neighbours"]  # the strip shows the pairs to merge
        frames = [stepper.Frame(copies, s, f"ties {ties}, " + label(copies, s), ("window", "tree")) for s in shown]
        written += stepper.write(out, f"ties-{ties}", frames, fps=1.5,
                                 caption=f"12 copies of one triangle, r = 2, ties {ties}")
    return written


def stepper_3d(out: Path) -> list[Path]:
    """Lesson 4's PLOC in 3D on a real mesh (pyvista's airplane): the Morton curve, the clusters
    growing, the tree's boxes level by level, rendered offscreen (ploc.viz.stepper3d)."""
    import stepper

    from ploc.viz import stepper3d

    trace = traced("builtin:airplane")
    images = [(label, image) for _, label, image in stepper3d.render_pngs(trace, stepper3d.frames(trace))]
    return stepper.write_images(out, "ploc-3d-airplane", images, fps=1.2,
                                caption="PLOC on pyvista's airplane (2,452 triangles, r = 14) in 3D: the Morton "
                                        "curve, the clusters growing, the tree's boxes by depth")


# ---------------------------------------------------------------------------------------------
# Plots of what the lessons measure

def bvh_levels(out: Path) -> Path:
    """Lesson 1: the PLOC BVH of the teaching scene, its node boxes at the first depths."""
    from matplotlib.patches import Rectangle

    bvh = build(load_scene("builtin:teaching"), Config(radius=14), impl="vectorized").bvh
    fig = Figure(figsize=(11, 3.0))
    axs = fig.subplots(1, 4)
    level = [0]
    for depth, ax in enumerate(axs):
        for v in level:
            lo, hi = bvh.lo[v], bvh.hi[v]
            ax.add_patch(Rectangle((lo[0], lo[1]), hi[0] - lo[0], hi[1] - lo[1], fill=False, lw=1.2,
                                   edgecolor="tab:blue"))
        for p in range(bvh.node_count):
            if bvh.left[p] < 0:
                lo, hi = bvh.lo[p], bvh.hi[p]
                ax.add_patch(Rectangle((lo[0], lo[1]), hi[0] - lo[0], hi[1] - lo[1], color="0.6", alpha=0.5))
        ax.set_xlim(bvh.lo[0][0] - 0.02, bvh.hi[0][0] + 0.02)
        ax.set_ylim(bvh.lo[0][1] - 0.02, bvh.hi[0][1] + 0.02)
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title(f"depth {depth}: {len(level)} node{'s' if len(level) > 1 else ''}", fontsize=9)
        level = [c for v in level for c in (bvh.left[v], bvh.right[v]) if c >= 0]
    fig.suptitle("PLOC's BVH over builtin:teaching: the node boxes at depths 0-3 (primitives in grey)",
                 fontsize=10)
    fig.tight_layout()
    return save(fig, out / "figures" / "bvh-levels.png")


def sah_trees(out: Path) -> Path:
    """Lesson 1: the SAH cost of the three trees lesson 1's code builds."""
    code = lesson_code(1)
    fig = Figure(figsize=(9, 3.0))
    axs = fig.subplots(1, 2)
    for ax, spec in zip(axs, ("builtin:teaching", "builtin:city")):
        trees = code.three_trees(spec)
        names = list(trees)
        costs = [code.sah_by_hand(trees[n]) for n in names]
        ax.barh(range(len(names)), costs, color=["0.6", "tab:blue", "tab:orange"])
        ax.set_yticks(range(len(names)), names, fontsize=8)
        ax.set_xscale("log")
        ax.set_xlabel("SAH cost (log scale; lower is better)", fontsize=8)
        ax.set_title(spec, fontsize=9)
        for y, c in enumerate(costs):
            ax.text(c, y, f" {c:.1f}", va="center", fontsize=8)
        ax.set_xlim(min(costs) * 0.7, max(costs) * 3)
    fig.tight_layout()
    return save(fig, out / "figures" / "sah-trees.png")


def merges_per_iteration(out: Path) -> Path:
    """Lesson 2: how many mutual pairs merge in each iteration, with the full window."""
    code = lesson_code(2)
    fig = Figure(figsize=(9, 2.8))
    axs = fig.subplots(1, 2)
    for ax, spec in zip(axs, ("builtin:teaching", "builtin:random:n=200")):
        n = len(load_scene(spec))
        _, merges = code.ploc_clusters(traced(spec, radius=n - 1))
        ax.bar(range(len(merges)), merges, color="tab:blue")
        ax.set_xlabel("iteration", fontsize=8)
        ax.set_ylabel("merges", fontsize=8)
        ax.set_title(f"{spec}: {n - 1} merges in {len(merges)} iterations (r = n - 1)", fontsize=9)
    fig.tight_layout()
    return save(fig, out / "figures" / "merges-per-iteration.png")


def radius_tradeoff(out: Path) -> Path:
    """Lesson 3: SAH cost and work against the radius, as lesson 3's code measures them."""
    code = lesson_code(3)
    fig = Figure(figsize=(10, 3.2))
    axs = fig.subplots(1, 3)
    for spec in code.SCENES:
        rows = code.measure(spec)
        r = [row["radius"] for row in rows]
        base = next(row for row in rows if row["radius"] == 14)
        axs[0].plot(r, [row["sah"] / base["sah"] for row in rows], "o-", label=spec, ms=3)
        axs[1].plot(r, [row["evaluations"] for row in rows], "o-", label=spec, ms=3)
        axs[2].plot(r, [row["seconds"] * 1e3 for row in rows], "o-", label=spec, ms=3)
    for ax, label in zip(axs, ("SAH cost / SAH cost at r = 14", "distance evaluations", "build time (ms)")):
        ax.set_xscale("log")
        ax.set_xlabel("search radius r", fontsize=8)
        ax.set_title(label, fontsize=9)
        ax.tick_params(labelsize=7)
    axs[1].set_yscale("log")
    axs[2].set_yscale("log")
    axs[0].legend(fontsize=7)
    fig.suptitle("measured by lesson 3's code during this docs build (vectorized reference, this machine)",
                 fontsize=9)
    fig.tight_layout()
    return save(fig, out / "figures" / "radius-tradeoff.png")


def tie_rules(out: Path) -> Path:
    """Lesson 7: iterations per tie rule on copies of one triangle."""
    code = lesson_code(7)
    rows = code.iterations_per_rule()
    fig = Figure(figsize=(5, 3.0))
    ax = fig.subplots()
    n = [row[0] for row in rows]
    ax.plot(n, [row[1] for row in rows], "o-", label="paper: lowest index wins")
    ax.plot(n, [row[2] for row in rows], "o-", label="robust: nearer offset, then parity")
    ax.set_xscale("log", base=2)
    ax.set_yscale("log", base=2)
    ax.set_xlabel("n copies of one triangle", fontsize=8)
    ax.set_ylabel("PLOC iterations", fontsize=8)
    ax.legend(fontsize=8)
    ax.set_title("every distance equal: only the tie rule decides", fontsize=9)
    fig.tight_layout()
    return save(fig, out / "figures" / "tie-rules.png")


def divergence(out: Path) -> Path:
    """Lesson 8: the search around the first diverging cluster, reference and planted bug side by side."""
    from ploc.viz.steps import Step
    from ploc.viz.views import draw

    from ploc.reference.spec.compare import compare_traces

    code = lesson_code(8)
    spec, config = "builtin:random:n=300", Config(radius=4)
    good = build(load_scene(spec), config, impl="sequential", record=True).trace
    bad = code.buggy_trace(spec, config)
    d = compare_traces(good, bad)
    fig = Figure(figsize=(10, 5.2), layout="constrained")
    axs = fig.subplots(2, 1)
    for ax, trace, label in ((axs[0], good, "reference"), (axs[1], bad, "planted bug")):
        draw(ax, trace, "window", Step("nearest_neighbours", d.iteration), cluster=d.index)
        ax.set_title(f"{label}: slot {d.index} picks {int(trace.iteration(d.iteration)['nn'][d.index])}",
                     fontsize=9)
    fig.suptitle(str(d), fontsize=9)
    return save(fig, out / "figures" / "divergence.png")


PLOTS = (bvh_levels, sah_trees, merges_per_iteration, radius_tradeoff, tie_rules, divergence)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default=str(DEFAULT_OUT), help="output folder (default docs/generated)")
    args = p.parse_args(argv)
    out = Path(args.out).resolve()
    os.chdir(ROOT)  # file names in the outputs (and the checker's reports) read from the repository root
    start = time.perf_counter()
    written = lesson_outputs(out) + trace_views(out) + stepper_3d(out) + [plot(out) for plot in PLOTS]
    with atomic_path(out / "STAMP") as tmp:
        tmp.write_text("".join(f"{path.relative_to(out)}\n" for path in written))
    print(f"docs build step: wrote {len(written)} files to {out} in {time.perf_counter() - start:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
