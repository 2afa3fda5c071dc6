"""PLOC in 3D, step by step: the Morton curve through the centroids, the clusters growing over the
iterations, and the boxes of the tree level by level, drawn with pyvista from a trace.

The frames, in order:

    curve        the mesh in light grey and the Morton curve: the primitives' centroids joined in
                 sorted order, coloured from the first to the last (step 3, the sort)
    clusters:K   the mesh coloured by cluster at the start of iteration K (the cluster boxes too,
                 once there are few enough to read)
    boxes:D      the binary tree's boxes at depth D (the nodes at that depth and the leaves above)

A cluster keeps its colour while it grows: its colour is that of the first primitive in Morton
order it holds, and a merge keeps the lower one, so a frame shows which cluster absorbed which.
Colours of neighbouring positions lie far apart on the hue circle (pyvista3d.distinct_colours).

`render_pngs` draws frames offscreen (the docs' 3D stepper; `ploc view --3d --save`), `show` opens
an interactive window that steps through them with the arrow keys and a slider (`ploc view --3d`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ploc.reference.spec.errors import PlocError

from ploc.viz import pyvista3d
from ploc.viz.tracedata import data

MAX_CLUSTER_FRAMES = 16
DEPTHS = (1, 2, 3, 4, 6)
BOXES_SHOWN_BELOW = 80  # cluster boxes drawn once there are at most this many clusters
ZOOM = 1.55  # on pyvista3d's camera, which leaves room for three panels' worth of margin


@dataclass(frozen=True)
class Frame3D:
    kind: str        # "curve", "clusters" or "boxes"
    value: int = 0   # the iteration (clusters) or the depth (boxes)

    @property
    def name(self) -> str:
        return self.kind if self.kind == "curve" else f"{self.kind}:{self.value}"


def frames(trace, iterations=None, depths=DEPTHS) -> list[Frame3D]:
    """The curve, then the clusters at `iterations` (default: up to MAX_CLUSTER_FRAMES of them,
    evenly spaced, first and last included), then the tree's boxes at `depths` (those it has)."""
    k = trace.iterations
    if iterations is None:
        count = min(k, MAX_CLUSTER_FRAMES)
        iterations = sorted({int(round(x)) for x in np.linspace(0, k - 1, count)}) if k else []
    height = data(trace).tree.height
    return ([Frame3D("curve")] + [Frame3D("clusters", int(i)) for i in iterations]
            + [Frame3D("boxes", int(d)) for d in depths if 0 < d <= height])


def parse_frame(text: str, trace) -> Frame3D:
    """'curve', 'clusters:K' (or an iteration number, or nearest_neighbours:K), 'boxes:D'."""
    name, _, value = text.strip().partition(":")
    if name == "curve" and not value:
        return Frame3D("curve")
    if name.isdigit() and not value:
        name, value = "clusters", name
    if name in ("nearest_neighbours", "mutual_merges", "compaction", "search", "merge"):
        name = "clusters"
    if name not in ("clusters", "boxes") or not value.isdigit():
        raise PlocError(f"3D step {text!r}: give curve, clusters:K (an iteration), or boxes:D (a depth)")
    n = int(value)
    top = trace.iterations - 1 if name == "clusters" else data(trace).tree.height
    if not 0 <= n <= top:
        raise PlocError(f"3D step {text!r} is out of range: {name} goes from 0 to {top}")
    return Frame3D(name, n)


def stable_labels(trace, k: int) -> np.ndarray:
    """(N,) per primitive: the sorted position of the first primitive (in Morton order) of its
    cluster at the start of iteration k; unchanged for the cluster that survives a merge."""
    d = data(trace)
    slots = d.primitive_labels(k)
    position = np.empty(trace.primitives, np.int64)
    position[d.order] = np.arange(trace.primitives)
    first = np.full(int(slots.max()) + 1, trace.primitives, np.int64)
    np.minimum.at(first, slots, position)
    return first[slots]


def label(trace, frame: Frame3D) -> str:
    d = data(trace)
    if frame.kind == "curve":
        return f"the Morton curve: {trace.primitives:,} centroids joined in sorted order (step 3)"
    if frame.kind == "clusters":
        count = len(d.clusters(frame.value))
        return f"iteration {frame.value} of {trace.iterations}: {count:,} clusters"
    boxes = len(d.tree.cut(frame.value))
    return f"the tree at depth {frame.value}: {boxes:,} boxes"


def _curve(plotter, trace, pv) -> dict:
    d = data(trace)
    n = trace.primitives
    leaves = np.arange(n - 1, 2 * n - 1)  # leaf N-1+p holds the sorted primitive p
    points = d.centres(leaves).astype(np.float32)
    plotter.add_mesh(pyvista3d.mesh(trace, pv), color="#dcdcdc", opacity=0.25)
    line = pv.PolyData(points, lines=np.concatenate([[n], np.arange(n)]) if n > 1 else None)
    line.point_data["position"] = np.arange(n, dtype=np.float32)
    plotter.add_mesh(line, scalars="position", cmap="turbo", line_width=2.5, show_scalar_bar=False,
                     lighting=False, render_lines_as_tubes=False)
    return {"frame": "curve", "points": n}


def _clusters(plotter, trace, k: int, pv) -> dict:
    d = data(trace)
    poly = pyvista3d.mesh(trace, pv)
    labels = stable_labels(trace, k)[poly.cell_data["primitive"]]
    poly.cell_data["rgb"] = pyvista3d.distinct_colours(labels)
    plotter.add_mesh(poly, scalars="rgb", rgb=True, show_scalar_bar=False)
    ids = d.clusters(k)
    if len(ids) <= BOXES_SHOWN_BELOW:
        plotter.add_mesh(pyvista3d.boxes_polydata(d.lo[ids], d.hi[ids], pv), color="#404040", line_width=1.2,
                         lighting=False)
    return {"frame": f"clusters:{k}", "clusters": int(len(ids)), "colours": int(len(np.unique(labels)))}


def _boxes(plotter, trace, depth: int, pv) -> dict:
    d = data(trace)
    nodes = d.tree.cut(depth)
    plotter.add_mesh(pyvista3d.mesh(trace, pv), color="#d0d0d0", opacity=0.35)
    lines = pyvista3d.boxes_polydata(d.lo[nodes], d.hi[nodes], pv)
    lines.cell_data["rgb"] = np.repeat(pyvista3d.distinct_colours(np.arange(len(nodes))), 12, axis=0)
    plotter.add_mesh(lines, scalars="rgb", rgb=True, line_width=2.0 if len(nodes) < 200 else 1.0,
                     show_scalar_bar=False, lighting=False)
    return {"frame": f"boxes:{depth}", "boxes": int(len(nodes))}


def _camera(plotter, trace) -> None:
    """pyvista3d's oblique view, closer: one view alone fills the window."""
    pyvista3d._camera(plotter, trace)
    plotter.camera.zoom(ZOOM)


def _draw(plotter, trace, frame: Frame3D, pv) -> dict:
    # Only this frame's own actors go: clear_actors would also take the slider widget's.
    for name in getattr(plotter, "_ploc_frame_actors", ()):
        plotter.remove_actor(name, render=False)
    before = set(plotter.renderer.actors)
    drawn = _draw_frame(plotter, trace, frame, pv)
    plotter._ploc_frame_actors = [name for name in plotter.renderer.actors if name not in before]
    return drawn


def _draw_frame(plotter, trace, frame: Frame3D, pv) -> dict:
    if frame.kind == "curve":
        drawn = _curve(plotter, trace, pv)
    elif frame.kind == "clusters":
        drawn = _clusters(plotter, trace, frame.value, pv)
    else:
        drawn = _boxes(plotter, trace, frame.value, pv)
    plotter.add_text(label(trace, frame), font_size=12, position="upper_left", name="label", color="black")
    return drawn


def render_pngs(trace, shown: list[Frame3D], size=(900, 680)) -> list[tuple[Frame3D, str, np.ndarray]]:
    """(frame, label, RGB image) for each frame, drawn offscreen with one camera for all."""
    if "nodes/lo" not in trace.arrays or not trace.iterations:
        raise PlocError("the 3D stepper needs a trace with iterations and nodes (ploc trace SCENE -o FILE)")
    pv = pyvista3d._pyvista(True)
    plotter = pv.Plotter(off_screen=True, window_size=size)
    plotter.set_background("white")
    out = []
    try:
        for n, frame in enumerate(shown):
            _draw(plotter, trace, frame, pv)
            if n == 0:
                _camera(plotter, trace)
            out.append((frame, label(trace, frame), plotter.screenshot(return_img=True)))
    finally:
        plotter.close()
    return out


def save_png(trace, frame: Frame3D, path, size=(900, 680)) -> dict:
    from PIL import Image

    from ploc.reference.io.files import atomic_path

    (_, text, image), = render_pngs(trace, [frame], size)
    with atomic_path(path) as tmp:
        Image.fromarray(image).save(tmp, format="PNG", optimize=True)
    return {"path": str(path), "frame": frame.name, "label": text, "size": [int(image.shape[1]), int(image.shape[0])]}


def show(trace, start: Frame3D | None = None, size=(1000, 760)) -> None:
    """An interactive window: the Right / Left keys step to the next / previous frame, a slider picks any."""
    if not pyvista3d.has_display():
        raise PlocError("no display for an interactive 3D window ($DISPLAY is unset): "
                        "write a frame with --save FILE.png")
    pv = pyvista3d._pyvista(False)
    shown = frames(trace)
    if start is not None and start not in shown:
        shown = sorted(set(shown) | {start}, key=lambda f: (("curve", "clusters", "boxes").index(f.kind), f.value))
    plotter = pv.Plotter(window_size=size, title=f"PLOC in 3D: {trace.primitives:,} primitives")
    plotter.set_background("white")
    state = {"at": shown.index(start) if start is not None else 0}

    def go(index: int) -> None:
        state["at"] = max(0, min(len(shown) - 1, int(round(index))))
        _draw(plotter, trace, shown[state["at"]], pv)
        plotter.add_text(f"frame {state['at'] + 1} of {len(shown)}   Right / Left: step   drag to turn, wheel to zoom",
                         position="lower_left", font_size=9, color="#505050", name="help")
        plotter.render()

    go(state["at"])
    _camera(plotter, trace)
    slider = plotter.add_slider_widget(lambda v: go(v - 1), [1, len(shown)], value=state["at"] + 1, title="frame",
                                       fmt="%.0f", pointa=(0.25, 0.08), pointb=(0.75, 0.08), color="#505050",
                                       title_color="#202020", style="modern")

    def step(delta: int) -> None:
        go(state["at"] + delta)
        slider.GetRepresentation().SetValue(state["at"] + 1)

    plotter.add_key_event("Right", lambda: step(1))
    plotter.add_key_event("Left", lambda: step(-1))
    plotter.show()


def notebook_view(trace, clusters: int = 6, depths=(2, 4), size=(720, 540)):
    """In Jupyter: a few frames (the curve, `clusters` iterations evenly spaced, the boxes at
    `depths`) drawn offscreen, stepped with an ipywidgets slider; without ipywidgets, shown in turn.
    Returns what it displays (the widget box, or the list of images)."""
    from io import BytesIO

    from PIL import Image

    k = trace.iterations
    iterations = sorted({int(round(x)) for x in np.linspace(0, k - 1, min(clusters, k))}) if k else []
    rendered = render_pngs(trace, frames(trace, iterations, depths), size)

    def png(image) -> bytes:
        buffer = BytesIO()
        Image.fromarray(image).save(buffer, format="PNG")
        return buffer.getvalue()

    pictures = [(text, png(image)) for _, text, image in rendered]
    try:
        import ipywidgets
        from IPython.display import display
    except ImportError:
        return [Image.open(BytesIO(data)) for _, data in pictures]
    shown = ipywidgets.Image(value=pictures[0][1], format="png")
    caption = ipywidgets.Label(pictures[0][0])
    slider = ipywidgets.IntSlider(min=0, max=len(pictures) - 1, value=0, description="frame")

    def moved(change) -> None:
        caption.value, shown.value = pictures[change["new"]]

    slider.observe(moved, names="value")
    box = ipywidgets.VBox([ipywidgets.HBox([slider, caption]), shown])
    display(box)
    return box
