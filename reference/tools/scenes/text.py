"""Text scene files (OBJ, ASCII PLY, ASCII STL) read line by line, every line bounded.

A line longer than MAX_LINE_BYTES stops the reader at that line, before its bytes are split into
tokens (the tokens of one line take about ten times its bytes); numbers are checked as they are
read, so a bad value is named by its line whether or not anything else in the file is wrong.
"""

from __future__ import annotations

import math
from typing import BinaryIO, Iterator

import numpy as np

from ploc.reference.io.limits import MAX_LINE_BYTES
from ploc.reference.spec.errors import SceneError

FLOAT32_MAX = float(np.finfo(np.float32).max)


def too_long(source: str, number: int, limit: int) -> SceneError:
    return SceneError(f"{source}: line {number} is longer than the limit of {limit} bytes "
                      f"(set ${MAX_LINE_BYTES.name} to allow more)")


def bounded_lines(handle: BinaryIO, source: str, first: int = 1) -> Iterator[tuple[int, bytes]]:
    """(line number, line without its LF or CRLF) of a binary stream; a line over the limit is an error."""
    limit = MAX_LINE_BYTES.value
    number = first - 1
    while line := handle.readline(limit + 2):  # room for the CRLF of a line exactly at the limit
        number += 1
        body = line.rstrip(b"\r\n") if line.endswith(b"\n") else line
        if len(body) > limit:
            raise too_long(source, number, limit)
        yield number, body


def coordinate(token: bytes) -> tuple[float | None, str | None]:
    """(value, None) for a finite coordinate within float32, else (None, what is wrong)."""
    text = token.decode("latin-1")
    if b"_" in token:  # float() takes 1_000; no mesh format does
        return None, f"{text!r} is not a number"
    try:
        value = float(token)
    except ValueError:
        return None, f"{text!r} is not a number"
    if not math.isfinite(value):
        return None, f"{text!r} is not finite"
    if abs(value) > FLOAT32_MAX:
        return None, f"{text!r} overflows float32"
    return value, None


def integer(token: bytes) -> int | None:
    """A decimal integer token (an optional sign and digits only), else None."""
    body = token[1:] if token[:1] in (b"-", b"+") else token
    if not body.isdigit() or len(body) > 19:  # beyond 19 digits no index of a file in bounds fits
        return None
    return int(token)
