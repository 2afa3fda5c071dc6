"""What a boundary case reports, and the readable forms of the values it shows.

A lesson's `checks.py` calls the learner's function directly on the inputs where its step is
easy to get wrong, and returns the first few that differ from the reference as `Probe`s: the case
and the rule that decides it, the call with its inputs, the reference's value and the learner's
(float32 with their bits, keys in hex), and what the picture of it needs (checker/figure.py).
"""

from __future__ import annotations

import textwrap
import traceback
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ploc.lessons.checker.limits import LearnerExit, TimeLimit

MAX_SHOWN = 3  # failures reported per exercise: the first shows the picture, the rest the pattern
F32 = np.float32


@dataclass
class Probe:
    rule: str                 # "CASE. Rule: RULE": the boundary and the rule that decides it
    call: str                 # the call, with its inputs
    expected: str             # the reference's value, readable
    got: str                  # the learner's value, readable
    picture: dict = field(default_factory=dict)  # what checker.figure.draw_probe needs

    def lines(self) -> list[str]:
        case, _, rule = self.rule.partition(". Rule: ")
        rows = [("case", case), ("rule", rule), ("call", self.call), ("reference", self.expected), ("yours", self.got)]
        out = []
        for name, text in rows:
            if text:
                wrapped = textwrap.wrap(text, 96, break_long_words=False, break_on_hyphens=False) or [""]
                out += [f"{name + ':':11s}{wrapped[0]}"] + [f"{'':11s}{w}" for w in wrapped[1:]]
        return out


def f32(x) -> str:
    """A float32 with its bit pattern, so values equal to 7 digits but not to the bit show apart."""
    try:
        v = np.float32(x)
    except (TypeError, ValueError):
        return repr(x)
    kind = "" if isinstance(x, np.float32) else f" ({type(x).__name__}, not float32)"
    return f"{float(v)!r} (bits 0x{int(v.view(np.uint32)):08x}){kind}"


def bits(x) -> int:
    return int(np.float32(x).view(np.uint32))


def key_hex(k) -> str:
    if isinstance(k, (int, np.integer)) and 0 <= int(k) < 2 ** 64:
        k = int(k)
        return f"0x{k >> 32:08x}_{k & 0xFFFFFFFF:08x}"
    return f"{k!r} (not an integer in [0, 2^64))"


def box(x0, y0, x1, y1, z0=0.0, z1=0.0) -> tuple:
    return tuple(F32(v) for v in (x0, y0, z0, x1, y1, z1))


def call_text(name: str, *args, **kwargs) -> str:
    parts = [repr(a) if not isinstance(a, list) or len(a) <= 12 else f"[{len(a)} items]" for a in args]
    parts += [f"{k}={v!r}" for k, v in kwargs.items()]
    return f"{name}({', '.join(parts)})"


def attempt(call):
    """(value, None) or (None, what it raised): a learner's exception is a failure of this case."""
    try:
        return call(), None
    except (TimeLimit, LearnerExit, Exception) as e:  # noqa: BLE001 (the learner's code: show any error)
        return None, f"raised {type(e).__name__}: {e}{learner_line(e)}"


def learner_line(e: BaseException) -> str:
    """' at line N (text)' of the deepest frame outside PLOC Lab and the libraries: the learner's."""
    ours = Path(__file__).resolve().parents[2]
    frames = [f for f in traceback.extract_tb(e.__traceback__)
              if "site-packages" not in f.filename and not Path(f.filename).resolve().is_relative_to(ours)
              or "/solutions/" in f.filename]
    return f" at line {frames[-1].lineno} ({frames[-1].line})" if frames else ""


def precision_note(got_value, want_value, exact) -> str:
    """' (float64 or exact arithmetic gives X: decide in float32)' when the learner's value is what
    a wider precision gives and the reference's is float32's: the message of the float32 contract."""
    try:
        if got_value == exact and want_value != exact:
            return (" (that is the answer of float64 or exact arithmetic; the specification decides in "
                    "float32, every operation rounded to float32 in the order the rule gives)")
    except (TypeError, ValueError):
        pass
    return ""
