"""Animations of a trace, one frame per step: GIF through Pillow, MP4 through ffmpeg.

Frames are the same figures `ploc view` shows (views.render), drawn headless with Agg, so the
docs embed exactly what a student sees when stepping. MP4 uses the ffmpeg binary that the
imageio-ffmpeg wheel ships (no system ffmpeg needed), H.264 in yuv420p, which browsers play;
frames are padded to even sizes, as yuv420p requires. A long trace is thinned to at most
`max_frames` evenly spaced steps, always keeping the first and the last. Files are written to a
temporary name beside the target and renamed, so a reader never sees half an animation.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ploc.reference.io.files import atomic_path
from ploc.reference.spec.errors import PlocError

from ploc.viz import views as viewlib
from ploc.viz.steps import NEAREST_NEIGHBOURS, Step, steps

FORMATS = (".gif", ".mp4")


def frame_steps(trace, max_frames: int | None = None, detail: int | None = None) -> list[Step]:
    """The steps an animation shows: all of them, or `max_frames` spread evenly (first and last kept).
    With `detail` = d: every step of the first d iterations, then only the nearest_neighbours step of each later
    iteration (one frame per iteration: the clusters shrinking), then collapse."""
    everything = steps(trace)
    if detail is not None:
        if detail < 0:
            raise PlocError(f"--detail must be >= 0, got {detail}")
        everything = [s for s in everything if s.iteration is None or s.iteration < detail
                      or s.name == NEAREST_NEIGHBOURS]
    if max_frames is None or len(everything) <= max_frames:
        return everything
    if max_frames < 2:
        raise PlocError(f"--max-frames must be at least 2, got {max_frames}")
    picks = np.unique(np.linspace(0, len(everything) - 1, max_frames).round().astype(int))
    return [everything[i] for i in picks]


TEXT_SCALE = 0.7  # at the default 80 dpi a 6.5 pt legend is then 10 pixels tall, not 7


def frames(trace, step_list, views=viewlib.DEFAULT_VIEWS, dpi: int = 80, figsize=None, **options):
    """Yield one RGB frame (H, W, 3) uint8 per step, every frame the same size."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    width, height = figsize or viewlib.figure_size(len(views), views)
    # Fewer inches at a higher dpi: the same pixels, with text (legends above all) large enough to read.
    fig = Figure(figsize=(width * TEXT_SCALE, height * TEXT_SCALE), dpi=dpi / TEXT_SCALE)
    canvas = FigureCanvasAgg(fig)
    for step in step_list:
        viewlib.render(fig, trace, step, views, reuse_layout=True, **options)
        canvas.draw()
        rgb = np.asarray(canvas.buffer_rgba())[..., :3]
        h, w = rgb.shape[:2]
        yield np.pad(rgb, ((0, h % 2), (0, w % 2), (0, 0)), mode="edge")


def animate(trace, path, views=viewlib.DEFAULT_VIEWS, fps: float = 2.0, max_frames: int | None = 120,
            dpi: int = 80, detail: int | None = None, **options) -> dict:
    """Write `path` (.gif or .mp4); returns {"path", "format", "frames", "fps", "size", "steps"}."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in FORMATS:
        raise PlocError(f"{path}: the animation format comes from the extension: use .gif or .mp4")
    if not fps > 0:
        raise PlocError(f"--fps must be positive, got {fps}")
    views = viewlib.parse_views(views)
    step_list = frame_steps(trace, max_frames, detail)
    images = frames(trace, step_list, views, dpi, **options)
    with atomic_path(path) as tmp:
        size = _write_gif(tmp, images, fps) if suffix == ".gif" else _write_mp4(tmp, images, fps)
    return {"path": str(path), "format": suffix[1:], "frames": len(step_list), "fps": fps,
            "size": list(size), "steps": [str(s) for s in step_list]}


def _write_gif(tmp: Path, images, fps: float) -> tuple[int, int]:
    from PIL import Image

    # One adaptive palette per frame; frames never repeat (each title names its step), so Pillow
    # keeps every one of them.
    paletted = [Image.fromarray(rgb).quantize(colors=255, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
                for rgb in images]
    first, rest = paletted[0], paletted[1:]
    first.save(tmp, format="GIF", save_all=True, append_images=rest, duration=int(round(1000 / fps)), loop=0,
               disposal=1)
    return first.size


def _write_mp4(tmp: Path, images, fps: float) -> tuple[int, int]:
    import imageio_ffmpeg

    first = next(images)
    h, w = first.shape[:2]
    writer = imageio_ffmpeg.write_frames(str(tmp), (w, h), fps=fps, codec="libx264", pix_fmt_in="rgb24",
                                         pix_fmt_out="yuv420p", macro_block_size=1, quality=None,
                                         output_params=["-f", "mp4", "-crf", "23", "-preset", "medium",
                                                        "-movflags", "+faststart"],
                                         ffmpeg_log_level="error")
    writer.send(None)
    try:
        writer.send(np.ascontiguousarray(first))
        for rgb in images:
            writer.send(np.ascontiguousarray(rgb))
    finally:
        writer.close()
    return w, h


def count_frames(path) -> int:
    """Frames in a GIF (Pillow) or an MP4 (decoded by imageio-ffmpeg's ffmpeg, which counts them)."""
    path = Path(path)
    if path.suffix.lower() == ".gif":
        from PIL import Image

        with Image.open(path) as im:
            return im.n_frames
    import imageio_ffmpeg

    frames_, _ = imageio_ffmpeg.count_frames_and_secs(str(path))  # decodes the whole stream
    return frames_
