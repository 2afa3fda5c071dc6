"""The checker's picture of the first difference: a PNG a learner opens beside the report.

Each check draws into a folder of its own (`figure_path`), so two checks never share a picture.
Two sources:
- a direct case (a lesson's checks.py): the inputs drawn by kind: the cluster array as a strip
  of slots with nearest-neighbour arcs (merges_at, compaction, tie_key), the boxes of a search
  with the window i-r .. i+r and both answers (nearest_neighbour), both costs side by side
  (collapse_decision), or two 64-bit keys bit by bit, distance bits and tie bits in two colours
  (pack_key);
- a run in the pipeline: the reference's trace and the learner's, drawn side by side at the
  first divergence by ploc.viz (the search view around the diverging cluster, the merges, the
  compaction, or the collapse), as lesson 8 draws a planted bug.
matplotlib's Agg canvas (no display needed), written to a temporary name and renamed.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

REFERENCE, YOURS, SELECTED, QUIET = "#1b7837", "#c51b7d", "#2166ac", "#bbbbbb"


def figure_path(number: int, figure=None) -> Path:
    """The PNG of this check: `figure` when given, else a new folder of this run's own in the
    system's temp folder (never a shared name another run would overwrite)."""
    if figure not in (None, True):
        return Path(figure)
    folder = Path(tempfile.mkdtemp(prefix=f"ploc-lesson-{number:02d}-check-"))
    return folder / f"lesson-{number:02d}-first-difference.png"


def picture(result, runs, number: int, figure) -> str | None:
    """Draw the first difference of a failed check: its first boundary case, else the first
    pipeline run that diverged in a drawn step. None when it matched or nothing could be drawn."""
    from ploc.lessons.checker.hints import first

    if result.matches:
        return None
    title = f"lesson {number}, {result.function}(): the first difference"
    try:
        if result.boundary:
            probe = result.boundary[0]
            return str(draw_probe(probe, figure_path(number, figure),
                                  _wrap(f"{title}: {probe.rule.split('. Rule:')[0]}", 110)))
        for ref, outcome, trace in runs:
            d = outcome.divergence
            if d is not None and d.step in ("nearest_neighbours", "mutual_merges", "compaction", "collapse"):
                if trace is None:
                    return str(draw_traces(ref.trace, ref.trace, d, figure_path(number, figure),
                                           f"{title}: {ref.case}: {first(d)} (your run stopped; both panels "
                                           "show the reference)"))
                return str(draw_traces(ref.trace, trace, d, figure_path(number, figure),
                                       f"{title}: {ref.case}: {first(d)}"))
    except Exception as e:  # noqa: BLE001 (a picture must never hide the report)
        result.trace_note = f"(the picture could not be drawn: {type(e).__name__}: {e})"
    return None


def save(fig, path: Path) -> Path:
    from ploc.reference.io.files import atomic_path
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=100, format="png")
    return path


def _figure(width: float, height: float):
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height), layout="constrained")


def draw_probe(probe, path: Path, title: str) -> Path:
    picture = probe.picture or {}
    kind = picture.get("kind")
    fig = _figure(9, 3.6)
    ax = fig.subplots()
    if kind == "strip":
        _strip(ax, picture)
    elif kind == "window":
        _window(ax, picture)
    elif kind == "costs":
        _costs(ax, picture)
    elif kind == "keys" and "a" in picture:
        _keys(ax, picture)
    elif kind == "ranking":
        _ranking(ax, picture)
    else:
        ax.axis("off")
    fig.suptitle(title, fontsize=10)
    ax.set_title(_wrap(f"reference: {probe.expected}\nyours: {probe.got}"), fontsize=8)
    return save(fig, path)


def _wrap(text: str, width: int = 130) -> str:
    import textwrap

    return "\n".join(textwrap.fill(line, width) for line in text.splitlines())


def _slots(ax, n: int, labels=None, colours=None):
    from matplotlib.patches import Rectangle

    for s in range(n):
        ax.add_patch(Rectangle((s, 0), 0.9, 0.9, facecolor=(colours or {}).get(s, "white"), edgecolor="black"))
        ax.text(s + 0.45, 0.45, str(s) if labels is None else labels[s], ha="center", va="center", fontsize=9)
        ax.text(s + 0.45, -0.25, f"slot {s}", ha="center", va="center", fontsize=7, color="#555555")
    ax.set_xlim(-0.5, n + 0.5)
    ax.set_aspect("equal")
    ax.axis("off")


def _arc(ax, a: int, b: int, colour: str, up: bool = True, style: str = "-"):
    from matplotlib.patches import FancyArrowPatch

    y = 0.95 if up else -0.05
    rad = -0.45 if (b > a) == up else 0.45
    ax.add_patch(FancyArrowPatch((a + 0.45, y), (b + 0.45, y), connectionstyle=f"arc3,rad={rad}",
                                 arrowstyle="-|>", mutation_scale=9, color=colour, linestyle=style, lw=1.2))


def _strip(ax, p: dict):
    n, nn = p["n"], p["nn"]
    colours = {p["i"]: "#d1e5f0"} if p.get("i") is not None else {}
    for s in p.get("marks", {}).get("reference", []):
        colours[s] = "#d9f0d3"
    labels = [str(c) for c in p["clusters"]] if "clusters" in p else None
    _slots(ax, n, labels, colours)
    for s, j in enumerate(nn):
        mutual = nn[j] == s
        _arc(ax, s, j, "#d6604d" if mutual else QUIET)
    if "next_position" in p:
        for s, q in enumerate(p["next_position"]):
            ax.text(s + 0.45, -0.6, f"{q}", ha="center", color=REFERENCE, fontsize=9)
        if p.get("yours") is not None:
            for s, q in enumerate(p["yours"][:n]):
                ax.text(s + 0.45, -0.95, f"{q}", ha="center", color=YOURS, fontsize=9)
        ax.text(-0.4, -0.6, "reference next_position", ha="right", color=REFERENCE, fontsize=8)
        ax.text(-0.4, -0.95, "yours", ha="right", color=YOURS, fontsize=8)
        ax.set_xlim(-3.5, n + 0.5)
    ax.set_ylim(-1.2, 2.2)
    ax.annotate("arcs: each slot's nearest neighbour (red: mutual pairs); green: the slots that create a node; "
                "blue: the slot asked about", (0.0, 1.0), xycoords="axes fraction", fontsize=7, va="top")


def _window(ax, p: dict):
    """The search's boxes. Boxes that coincide (a tie between copies) are drawn inset one inside the
    other and labelled together, so the reference's choice never hides the learner's."""
    from matplotlib.patches import Rectangle

    boxes, i, r = p["boxes"], p["i"], p["radius"]
    lo_slot, hi_slot = max(0, i - r), min(len(boxes) - 1, i + r)
    extent = max(max(b[3] for b in boxes) - min(b[0] for b in boxes),
                 max(b[4] for b in boxes) - min(b[1] for b in boxes), 1e-30)
    seen: dict[tuple, int] = {}
    for j, b in enumerate(boxes):
        inside = lo_slot <= j <= hi_slot
        colour = SELECTED if j == i else (REFERENCE if j == p.get("reference") else
                                          (YOURS if j == p.get("yours") else (QUIET if not inside else "#666666")))
        key = (b[0], b[1], b[3], b[4])
        depth = seen.get(key, 0)
        seen[key] = depth + 1
        inset = 0.03 * extent * depth
        ax.add_patch(Rectangle((b[0] + inset, b[1] + inset), max(b[3] - b[0] - 2 * inset, 1e-30),
                               max(b[4] - b[1] - 2 * inset, 1e-30), fill=False, edgecolor=colour,
                               lw=2.5 if colour != QUIET else 1, linestyle="-" if inside else ":"))
        ax.text(b[0] + inset + 0.09 * extent * depth, b[4] - inset, f"{j}", fontsize=9, color=colour,
                va="bottom" if depth == 0 else "top")
    ax.autoscale_view()
    ax.set_aspect("equal", adjustable="datalim")
    shared = [j for j in (p.get("reference"), p.get("yours")) if j is not None]
    note = ""
    if len(shared) == 2 and shared[0] != shared[1] and boxes[shared[0]][:6] == boxes[shared[1]][:6]:
        note = f"; slots {shared[0]} and {shared[1]} are the same box (drawn inset): only the tie rule tells them apart"
    ax.set_xlabel(_wrap(f"cluster {i} (blue), its window slots {lo_slot} .. {hi_slot} (solid; outside dotted); "
                        f"reference's choice green, yours magenta{note}", 120), fontsize=8)


def _costs(ax, p: dict):
    import numpy as np

    ref, mine = p.get("reference"), p.get("yours")
    x = np.arange(2)
    ax.bar(x - 0.2, ref[:2], 0.4, color=REFERENCE, label=f"reference (collapsible {ref[2]})")
    if mine:
        ax.bar(x + 0.2, mine[:2], 0.4, color=YOURS, label=f"yours (collapsible {mine[2]})")
    ax.set_xticks(x, ["cost_leaf", "cost_interior"])
    ax.legend(fontsize=8, loc="lower right")


def _keys(ax, p: dict):
    from matplotlib.patches import Rectangle

    for row, (name, (d, t, key), bits) in enumerate((("first", p["a"], p["distance_bits"][0]),
                                                      ("second", p["b"], p["distance_bits"][1]))):
        y = 1.4 - row * 1.2
        for b in range(64):
            on = (key >> (63 - b)) & 1
            # Colour by where the reference puts them: distance bits high, tie code low.
            colour = "#4393c3" if b < 32 else "#f4a582"
            ax.add_patch(Rectangle((b, y), 0.9, 0.8, facecolor=colour if on else "white", edgecolor=colour))
        ax.text(-1, y + 0.4, f"{name}: ({d:.9g}, {t})", ha="right", va="center", fontsize=8)
        ax.text(65, y + 0.4, f"distance bits 0x{bits:08x}, tie {t}", ha="left", va="center", fontsize=7)
    ax.set_xlim(-22, 90)
    ax.set_ylim(-0.2, 2.6)
    ax.axis("off")
    ax.text(0, 2.35, "your two keys, bit 63 on the left; blue: the bits where the distance belongs, orange: the "
            "tie code's (filled = 1)", fontsize=7)


def _ranking(ax, p: dict):
    n, i = p["n"], p["i"]
    _slots(ax, n, None, {i: "#d1e5f0"})
    for rank, j in enumerate(p["reference"]):
        ax.text(j + 0.45, 1.25, f"{rank + 1}", ha="center", color=REFERENCE, fontsize=10)
    for rank, j in enumerate(p.get("yours") or []):
        ax.text(j + 0.45, 1.65, f"{rank + 1}", ha="center", color=YOURS, fontsize=10)
    ax.text(-0.4, 1.25, "reference rank", ha="right", color=REFERENCE, fontsize=8)
    ax.text(-0.4, 1.65, "your rank", ha="right", color=YOURS, fontsize=8)
    ax.set_xlim(-3, n + 0.5)
    ax.set_ylim(-0.5, 2.1)


def draw_traces(reference, mine, divergence, path: Path, title: str) -> Path:
    """The two runs at the first divergence, drawn by ploc.viz side by side."""
    from ploc.viz.steps import Step

    step = divergence.step
    view, cluster = {"nearest_neighbours": ("window", divergence.index), "mutual_merges": ("merges", None),
                     "compaction": ("compaction", None), "collapse": ("collapse", None)}.get(step, ("scene", None))
    k = divergence.iteration
    kind = step if step in ("nearest_neighbours", "mutual_merges", "compaction") and k is not None else "collapse"
    fig = _figure(12, 5.2)
    axs = fig.subplots(1, 2)
    for ax, trace, label in ((axs[0], reference, "reference"), (axs[1], mine, "yours")):
        options = {"cluster": cluster} if cluster is not None else {}
        shown = _panel(ax, trace, view, Step(kind, k if kind != "collapse" else None), options)
        note = "" if shown == view else f" (the {view} view could not draw this run: the scene instead)"
        view_title = ax.get_title()  # the view's own (e.g. "slot 21 → nearest neighbour 25, OUTSIDE its window")
        ax.set_title(f"{label}{note}" + (f"\n{view_title}" if view_title else ""), fontsize=9,
                     color=REFERENCE if label == "reference" else YOURS)
    fig.suptitle(_wrap(title, 150), fontsize=9)
    return save(fig, path)


def _panel(ax, trace, view: str, step, options: dict) -> str:
    """Draw `view` of one run; the scene if that view cannot draw it (said in the panel's title).
    Returns the view drawn. The window strip draws a wrong search too (a nearest neighbour outside
    its window is an arc marked "outside the window", ploc.viz.window), so a search divergence
    shows the strip for both runs."""
    from ploc.viz.views import draw

    try:
        draw(ax, trace, view, step, **options)
        return view
    except (IndexError, ValueError, KeyError):
        ax.clear()
        draw(ax, trace, "scene", step)
        return "scene"
