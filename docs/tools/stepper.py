"""The docs' steppers: the frames of an animation as PNGs, and a snippet a page includes to step them.

A stepper is a folder of frames, `steppers/NAME/000.png ...`, each drawn by ploc.viz.views.render
from a real trace at twice the resolution of the old GIFs (1354 px wide for a 9.4-inch figure)
with the text a little larger than `ploc view` draws it, and three ways to show them:

    steppers/NAME.txt      for a page one folder down (the lessons):  --8<-- "docs/generated/steppers/NAME.txt"
    steppers/NAME.top.txt  for a page at the top of docs/ (index.md): --8<-- "docs/generated/steppers/NAME.top.txt"
    steppers/NAME.html     a page of its own, to open from disk or project in a class

(The snippets are .txt, not .md, so MkDocs does not build them as pages of their own.)

Each snippet holds the frames as Markdown images in a `<div class="ploc-stepper">` (md_in_html),
so MkDocs checks and rewrites their paths like any image's, and the frame's label as its alt
text; docs/tools/stepper.js and stepper.css are inlined, so a page needs nothing in mkdocs.yml
and nothing is fetched at run time: it works from file://. Files are written to temporary names
and renamed.
"""

from __future__ import annotations

import html
from dataclasses import dataclass, field
from pathlib import Path

from matplotlib.figure import Figure

from ploc.reference.io.files import atomic_path
from ploc.viz import views as viewlib

HERE = Path(__file__).resolve().parent
RESOLUTION = 144  # pixels per inch of a figure at scale 1: twice the 72 of the old GIFs
TEXT_SCALE = 0.78  # the figure is drawn this many times its inches at RESOLUTION / TEXT_SCALE: same pixels, larger text


@dataclass
class Frame:
    trace: object
    step: object
    label: str
    views: tuple = viewlib.DEFAULT_VIEWS
    options: dict = field(default_factory=dict)


TALL_VIEWS = {("collapse",): 1.5}  # the collapse tree alone: its two-line cost labels need the height


def figure(views, scale: float = TEXT_SCALE) -> Figure:
    width, height = viewlib.figure_size(len(views), views)
    height *= TALL_VIEWS.get(tuple(views), 1.0)
    return Figure(figsize=(width * scale, height * scale), dpi=RESOLUTION / scale)


def save_png(fig: Figure, path: Path) -> Path:
    """The figure as a 256-colour PNG: a third of the bytes of a full-colour one, the same picture
    to the eye (flat colours and antialiased text; no dithering)."""
    import numpy as np
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from PIL import Image

    canvas = fig.canvas if isinstance(fig.canvas, FigureCanvasAgg) else FigureCanvasAgg(fig)
    canvas.draw()
    rgb = Image.fromarray(np.asarray(canvas.buffer_rgba())[..., :3])
    small = rgb.quantize(colors=256, method=Image.Quantize.FASTOCTREE, dither=Image.Dither.NONE)
    with atomic_path(path) as tmp:
        small.save(tmp, format="PNG", compress_level=7)
    return path


def save_picture(path: Path, trace, step, views, **options) -> Path:
    """One still at the steppers' resolution (the docs' figures of single steps)."""
    fig = figure(views)
    viewlib.render(fig, trace, step, views, **options)
    return save_png(fig, path)


def write(out: Path, name: str, frames: list[Frame], fps: float = 1.5, caption: str = "") -> list[Path]:
    """Render `frames` into out/steppers/NAME/ and write the three ways to show them."""
    folder = out / "steppers" / name
    fig = figure(frames[0].views)
    written = []
    for n, f in enumerate(frames):
        viewlib.render(fig, f.trace, f.step, f.views, reuse_layout=True, **f.options)
        written.append(save_png(fig, folder / f"{n:03d}.png"))
    return written + _show(out, name, [f.label for f in frames], len(frames), fps, caption)


def write_images(out: Path, name: str, images: list, fps: float = 1.5, caption: str = "") -> list[Path]:
    """A stepper of frames drawn elsewhere (the 3D ones, by ploc.viz.stepper3d): (label, RGB array)
    pairs, saved as PNGs into out/steppers/NAME/ with the same three ways to show them."""
    from PIL import Image

    folder = out / "steppers" / name
    written = []
    for n, (_, image) in enumerate(images):
        small = Image.fromarray(image).quantize(colors=256, method=Image.Quantize.FASTOCTREE,
                                                dither=Image.Dither.NONE)
        with atomic_path(folder / f"{n:03d}.png") as tmp:
            small.save(tmp, format="PNG", compress_level=7)
        written.append(folder / f"{n:03d}.png")
    return written + _show(out, name, [label for label, _ in images], len(images), fps, caption)


def _show(out: Path, name: str, labels: list[str], count: int, fps: float, caption: str) -> list[Path]:
    """The snippets and the page of stepper NAME, and no frame left from a longer one."""
    folder = out / "steppers" / name
    written = []
    for stale in sorted(folder.glob("*.png"))[count:]:  # a shorter stepper than the last build's
        stale.unlink()
    for suffix, prefix in ((".txt", "../generated/steppers/"), (".top.txt", "generated/steppers/")):
        path = out / "steppers" / f"{name}{suffix}"
        with atomic_path(path) as tmp:
            tmp.write_text(snippet(name, labels, prefix + name, fps, caption))
        written.append(path)
    path = out / "steppers" / f"{name}.html"
    with atomic_path(path) as tmp:
        tmp.write_text(page(name, labels, name, fps, caption))
    written.append(path)
    return written


def _inline(file: str) -> str:
    """stepper.js or stepper.css without blank lines (a blank line would end Markdown's raw HTML block)."""
    return "\n".join(line for line in (HERE / file).read_text().splitlines() if line.strip())


def _alt(label: str) -> str:
    """A label as Markdown alt text: brackets and backslashes escaped, one line."""
    return " ".join(label.split()).replace("\\", "\\\\").replace("[", "\\[").replace("]", "\\]")


def snippet(name: str, labels: list[str], prefix: str, fps: float, caption: str) -> str:
    images = "\n".join(f"![{_alt(label)}]({prefix}/{n:03d}.png)" + ("" if n == 0 else "{ loading=lazy }")
                       for n, label in enumerate(labels))
    note = f"<p class=\"ploc-stepper-caption\">{html.escape(caption)}</p>\n\n" if caption else ""
    return (f"<!-- stepper {name}: {len(labels)} frames drawn from real traces by docs/tools/generate.py. "
            f"Keys when it has focus: left/right step, space play/pause, Home/End, f full screen. -->\n"
            f"<style>\n{_inline('stepper.css')}\n</style>\n\n"
            f"<div class=\"ploc-stepper\" data-fps=\"{fps:g}\" data-name=\"{name}\" markdown=\"1\">\n\n"
            f"{images}\n\n</div>\n\n{note}"
            f"<script>\n{_inline('stepper.js')}\n</script>\n")


def page(name: str, labels: list[str], prefix: str, fps: float, caption: str) -> str:
    images = "\n".join(f"<img alt=\"{html.escape(label)}\" src=\"{prefix}/{n:03d}.png\""
                       + ("" if n == 0 else " loading=\"lazy\"") + ">" for n, label in enumerate(labels))
    return (f"<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>PLOC Lab: {name}</title>\n"
            f"<style>\nbody {{ font-family: system-ui, sans-serif; margin: 1.5em auto; max-width: 1400px; }}\n"
            f"{_inline('stepper.css')}\n</style></head>\n<body>\n<h1>{html.escape(caption or name)}</h1>\n"
            f"<div class=\"ploc-stepper\" data-fps=\"{fps:g}\" data-name=\"{name}\">\n{images}\n</div>\n"
            f"<script>\n{_inline('stepper.js')}\n</script>\n</body></html>\n")
