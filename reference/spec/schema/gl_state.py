"""The GL execution's state buffer: uint words that stay on the GPU between dispatches.

Every word once, with its offset; `make schemas` writes the GLSL `#define S_<NAME> <offset>` of
each (gpu/gl/shaders/state.glsl, included by common.glsl) and gpu/gl reads and writes the words
by the names of `OFFSET` here, so the shaders and the host cannot disagree on where a counter is.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Word:
    name: str
    offset: int
    count: int
    help: str


WORDS: tuple[Word, ...] = (
    Word("ABS_BITS", 0, 1, "max |coordinate| as float bits (atomicMax)"),
    Word("EXPONENT", 1, 1, "E of the normalised frame, written by boxes_centroids.comp"),
    Word("CENTROID_LO", 2, 3, "ordered bits of the smallest centroid per axis"),
    Word("CENTROID_HI", 5, 3, "ordered bits of the largest centroid per axis"),
    Word("COUNT", 8, 2, "cluster count, by iteration parity"),
    Word("NEXT_FREE", 10, 2, "interior ids still unassigned are 0 .. next_free-1, by parity"),
    Word("ITERATIONS", 12, 1, "PLOC iterations run so far"),
    Word("TOTAL", 13, 2, "the total of the last generic prefix scan (uvec2)"),
    Word("ARGS", 16, 6, "2 x 3 words: indirect dispatch arguments, by parity"),
    Word("BOX_LO", 24, 3, "ordered bits of the scene box (normalised frame), lo"),
    Word("BOX_HI", 27, 3, "and hi"),
)
WORDS_TOTAL = 32  # S_WORDS: the buffer's length in words
OFFSET = {w.name: w.offset for w in WORDS}


def _check_table() -> None:
    used: set[int] = set()
    for w in WORDS:
        span = set(range(w.offset, w.offset + w.count))
        assert not span & used and max(span) < WORDS_TOTAL, f"state word {w.name} overlaps another or the end"
        used |= span


_check_table()
