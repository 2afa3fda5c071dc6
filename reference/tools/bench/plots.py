"""The bench's plots (matplotlib, written as PNG):

- per scene, build time against SAH cost and against ray cost (c_T·visits + c_I·tests per ray,
  the SAH's own weights on the measured counts), every method a point, the Pareto front (no other
  method both faster and cheaper) drawn as a step line through ringed points;
- SAH cost against the radius r, one panel per scene: PLOC with both leaf modes and the two
  option variants (a growing radius, extended Morton codes), the baselines as horizontal lines.
Every figure carries the machine caption (CPU, cores, threads) and the date.
"""

from __future__ import annotations

import re
from pathlib import Path

from ploc.reference.io.files import atomic_path
from ploc.reference.tools.bench.engine import pareto_front
from ploc.reference.tools.bench.machine import caption

STYLE = {  # family -> (marker, colour, label)
    "ploc": ("o", "tab:blue", "PLOC"),
    "ploc-grow": ("^", "tab:green", "PLOC, growing radius"),
    "ploc-extended": ("D", "tab:purple", "PLOC, extended Morton"),
    "execution": ("h", "tab:cyan", "PLOC, other execution"),
    "lbvh": ("X", "tab:orange", "LBVH"),
    "sweep": ("*", "tab:red", "full-sweep SAH"),
    "exact": ("P", "black", "exact clustering"),
    "embree": ("s", "tab:brown", "Embree (its own build; tree via rtcBuildBVH)"),
    "hlbvh": ("v", "tab:olive", "HLBVH"),
    "atrbvh": ("<", "tab:pink", "ATRBVH"),
    "aac-fast": (">", "tab:gray", "AAC-fast"),
    "aac-hq": ("d", "darkgoldenrod", "AAC-HQ"),
    "hploc": ("H", "navy", "H-PLOC"),
}


def slug(name: str) -> str:
    stem = Path(name).stem if not name.startswith("builtin:") else name[len("builtin:"):]
    return re.sub(r"[^A-Za-z0-9]+", "-", stem).strip("-").lower()


def _figure(cols: int, rows: int = 1, width: float = 5.2, height: float = 4.0):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(rows, cols, figsize=(width * cols, height * rows), squeeze=False)
    return plt, fig, axes


def _save(plt, fig, path: Path, machine: dict, right: float = 1.0) -> Path:
    fig.text(0.01, 0.005, caption(machine), fontsize=7, color="0.35")
    fig.tight_layout(rect=(0, 0.03, right, 1))
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=72)
    plt.close(fig)
    return path


def ray_cost_value(row: dict) -> float | None:
    ray = row.get("ray_cost")
    if not ray:
        return None
    c_t, c_i = row.get("sah_constants", (3.0, 2.0))
    return c_t * ray["node_visits"] + c_i * ray["prim_tests"]


def scene_plot(rows: list[dict], machine: dict, path: Path) -> Path:
    scene = rows[0]["scene"]
    plt, fig, axes = _figure(2, width=5.6)
    for ax, (metric, label) in zip(axes[0], ((lambda r: r.get("sah_cost"), "SAH cost"),
                                              (ray_cost_value, "ray cost per ray (c_T·visits + c_I·tests)"))):
        pts = [(r, r["build_seconds"] * 1e3, metric(r)) for r in rows
               if r.get("build_seconds") and metric(r) is not None]
        if not pts:  # e.g. the ray cost of a scene of boxes
            ax.text(0.5, 0.5, f"no {label.split(' (')[0]}: nothing to trace", ha="center", transform=ax.transAxes)
            ax.set_axis_off()
            continue
        seen = set()
        for r, x, y in pts:
            marker, colour, name = STYLE[r["family"]]
            hollow = r.get("leaves") == "1"
            ax.scatter([x], [y], marker=marker, s=42, facecolors="none" if hollow else colour, edgecolors=colour,
                       label=None if (name, hollow) in seen else f"{name}{' (1 prim/leaf)' if hollow else ''}")
            seen.add((name, hollow))
            if r["family"] == "ploc" and r.get("leaves") == "adaptive":
                ax.annotate(f"r={r['radius']}", (x, y), fontsize=6, xytext=(3, 3), textcoords="offset points")
        # The front among the numpy builders: Embree's native SIMD build times are another
        # technology, so its points are references, not front members.
        ours = [p for p in pts if p[0]["family"] != "embree"]
        front = pareto_front([(x, y) for _, x, y in ours])
        fx, fy = [ours[k][1] for k in front], [ours[k][2] for k in front]
        ax.step(fx, fy, where="post", color="0.5", lw=1, zorder=0, label="Pareto front (all but Embree)")
        ax.scatter(fx, fy, s=140, facecolors="none", edgecolors="0.5", lw=1)
        ax.set_xscale("log")
        ax.set_xlabel("build time (ms, median)")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    title = slug(scene)
    axes[0][0].set_title(f"{title} ({rows[0]['primitives']} primitives): build time against SAH cost", fontsize=9)
    axes[0][1].set_title(f"{title}: build time against ray cost", fontsize=9)
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, fontsize=7, loc="center right", frameon=False)
    return _save(plt, fig, path, machine, right=0.78)


def radius_plot(rows: list[dict], machine: dict, path: Path) -> Path:
    scenes = list(dict.fromkeys(r["scene"] for r in rows if r.get("radius")))
    cols = min(3, len(scenes)) or 1
    grid = (len(scenes) + cols - 1) // cols or 1
    plt, fig, axes = _figure(cols, grid, width=4.2, height=3.2)
    for k, scene in enumerate(scenes):
        ax = axes[k // cols][k % cols]
        sr = [r for r in rows if r["scene"] == scene and "sah_cost" in r]
        for family, leaves, style in (("ploc", "1", "o--"), ("ploc", "adaptive", "o-"),
                                      ("ploc-grow", "adaptive", "^-"), ("ploc-extended", "adaptive", "D-")):
            line = sorted((r["radius"], r["sah_cost"]) for r in sr if r["family"] == family and r["leaves"] == leaves)
            if line:
                colour = STYLE[family][1]
                ax.plot(*zip(*line), style, color=colour, ms=4, lw=1,
                        label=f"{STYLE[family][2]} [{leaves}]")
        for family, leaves in (("sweep", "adaptive"), ("exact", "adaptive"), ("lbvh", "adaptive")):
            for r in sr:
                if r["family"] == family and r["leaves"] == leaves:
                    ax.axhline(r["sah_cost"], color=STYLE[family][1], lw=0.8, ls=":", label=f"{STYLE[family][2]} [{leaves}]")
        for r in sr:
            if r["family"] == "embree" and r["quality"] == "medium":
                ax.axhline(r["sah_cost"], color=STYLE["embree"][1], lw=0.8, ls="-.", label="Embree medium")
        ax.set_xscale("log")
        ax.set_title(slug(scene), fontsize=8)
        ax.set_xlabel("radius r")
        ax.set_ylabel("SAH cost")
        ax.grid(alpha=0.3)
    for k in range(len(scenes), grid * cols):
        axes[k // cols][k % cols].axis("off")
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, fontsize=7, loc="lower right" if len(scenes) % cols else "center right",
               frameon=False)
    return _save(plt, fig, path, machine, right=1.0 if len(scenes) % cols else 0.8)


def write_plots(rows: list[dict], machine: dict, folder: Path, prefix: str = "bench") -> list[Path]:
    folder = Path(folder)
    paths = []
    for scene in dict.fromkeys(r["scene"] for r in rows):
        scene_rows = [r for r in rows if r["scene"] == scene and "skipped" not in r]
        if any("sah_cost" in r for r in scene_rows):
            paths.append(scene_plot(scene_rows, machine, folder / f"{prefix}-{slug(scene)}.png"))
    if any(r.get("radius") for r in rows):
        paths.append(radius_plot(rows, machine, folder / f"{prefix}-sah-vs-radius.png"))
    return paths
