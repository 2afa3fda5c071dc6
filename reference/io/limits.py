"""The declared limits of the reading boundary (docs/limits.md), each overridable by its variable.

Every file the CLI reads passes a reader that checks these declared limits BEFORE allocating
anything the file claims, and names the limit (its environment variable) in the error, so a user
who needs more knows what to set:

    PLOC_MAX_PRIMITIVES        primitives in one scene (all frames of an animation together)
    PLOC_MAX_VERTICES          vertices (positions) of one mesh file, counted as they are read
    PLOC_MAX_LINE_BYTES        bytes of one line (one statement, continuations joined) of a text
                               mesh file: OBJ, ASCII PLY, ASCII STL
    PLOC_MAX_ARCHIVE_MEMBERS   members of a .trace / .bvh zip (counted from the end record, before
                               zipfile parses its directory)
    PLOC_MAX_INFLATED_BYTES    bytes all members of one archive inflate to, enforced while inflating
    PLOC_MAX_META_BYTES        bytes of an archive's meta.json
    PLOC_MAX_JSON_BYTES        bytes of any other JSON document (bench JSON, glTF JSON)
    PLOC_MAX_NESTING_DEPTH     nesting of JSON values and of glTF node hierarchies
    PLOC_MAX_HEADER_BYTES      bytes of a text header (.npy header, PLY header)
    PLOC_MAX_FRAMES            frames of an animation (--frames, folders and (F, N, 3, 3) files)
    PLOC_MAX_PAPER_TIES        identical primitives built with --ties paper, and the iterations a
                               chain of equal-distance nearest neighbours can take (one merge per
                               iteration: time and trace size grow as the square of this count)
    PLOC_MAX_SOURCE_BYTES      bytes of a Python source a lesson check reads
    PLOC_MAX_RATIO             inflated / compressed bytes of one archive member over 1 MiB

The Rust debugger's copy (viz/egui/src/schema.rs) is generated from this file by `make schemas`.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

from ploc.reference.spec.errors import PlocError, TraceError


@dataclass(frozen=True)
class Limit:
    """A declared limit: a default, overridable by the environment variable `name`."""

    name: str
    default: int
    unit: str

    @property
    def value(self) -> int:
        """The limit in force: $NAME if set (a positive integer, e.g. 2e9 or 4_000_000), else the default."""
        text = os.environ.get(self.name, "").strip()
        if not text:
            return self.default
        try:
            value = int(float(text)) if any(c in text for c in ".eE") else int(text)
        except (ValueError, OverflowError):
            raise PlocError(f"${self.name}={text!r} is not a positive integer") from None
        if value < 1:
            raise PlocError(f"${self.name}={text!r} is not a positive integer")
        return value

    def check(self, amount: int, source: str, what: str, error: type[PlocError] = TraceError) -> None:
        """Raise `error` naming `source`, the amount and this limit when `amount` exceeds it."""
        limit = self.value
        if amount > limit:
            raise error(f"{source}: {what} {amount} exceeds the limit of {limit} {self.unit} "
                        f"(set ${self.name} to allow more)")


# Why these defaults: the largest scene the project builds is 12.6 million triangles (builtin:city,
# n=1024) and the scale benchmark tiles 10 million; 50 million float32 triangles are 1.8 GB, the
# most a lab machine with 16 GB should be asked to hold with its tree and trace.
MAX_PRIMITIVES = Limit("PLOC_MAX_PRIMITIVES", 50_000_000, "primitives")
# A triangle soup of the most primitives allowed has three vertices per triangle (a mesh that
# shares them has about half a vertex per triangle); 150 million float64 positions are 3.6 GB.
MAX_VERTICES = Limit("PLOC_MAX_VERTICES", 150_000_000, "vertices")
# An OBJ face or an ASCII PLY row is under a hundred bytes; a polygon of 100,000 corners fits in
# 1 MiB. A line is split into tokens only once it is known to fit (its tokens take ten times it).
MAX_LINE_BYTES = Limit("PLOC_MAX_LINE_BYTES", 1 << 20, "bytes")
# A trace holds 33 members (32 arrays and meta.json); four times that leaves room for new arrays.
MAX_ARCHIVE_MEMBERS = Limit("PLOC_MAX_ARCHIVE_MEMBERS", 128, "members")
# A 10-million-primitive trace inflates to about 3.5 GB; 8 GiB is twice that.
MAX_INFLATED_BYTES = Limit("PLOC_MAX_INFLATED_BYTES", 8 << 30, "bytes")
# meta.json holds a config and a list of arrays, a few kilobytes.
MAX_META_BYTES = Limit("PLOC_MAX_META_BYTES", 1 << 20, "bytes")
# A full bench.json is a few megabytes; a glTF's JSON rarely passes tens of megabytes.
MAX_JSON_BYTES = Limit("PLOC_MAX_JSON_BYTES", 256 << 20, "bytes")
# Our JSON nests 6 deep; glTF scenes exported from DCC tools nest nodes a few dozen deep. trimesh
# flattens a node chain in super-quadratic time (3000 nodes: over a minute; 256 took 16 ms). 127 is
# the deepest the debugger's JSON parser (serde_json) reads, so both readers refuse the same files.
MAX_NESTING_DEPTH = Limit("PLOC_MAX_NESTING_DEPTH", 127, "levels")
# numpy's own cap on a .npy header is 10000 bytes; real PLY headers are under a kilobyte.
MAX_HEADER_BYTES = Limit("PLOC_MAX_HEADER_BYTES", 1 << 20, "bytes")
NPY_MAX_HEADER_BYTES = 10_000  # numpy's read_array_header default; headers this writes are 128
# Each frame keeps its tree: a frame of the default city (3080 triangles) holds 260 kB, so a
# thousand frames are 260 MB, and 40 seconds of animation at 25 frames per second.
MAX_FRAMES = Limit("PLOC_MAX_FRAMES", 1_000, "frames")
# --ties paper merges one pair per iteration on identical primitives: n copies cost about n^2 / 2
# cluster visits. Measured (2-core lab machine, native): 8192 copies build in 1.6 s, but their
# trace takes 22 s, 1.5 GB of memory and 137 MB on disk; 4096 copies take a quarter of that.
MAX_PAPER_TIES = Limit("PLOC_MAX_PAPER_TIES", 4096, "identical primitives")
# A learner's exercise file is a page or two of Python.
MAX_SOURCE_BYTES = Limit("PLOC_MAX_SOURCE_BYTES", 1 << 20, "bytes")
# Deflate never inflates more than about 1032 to 1, so a member claiming more (a forged size) is
# refused from its directory entry, before the reader sets aside the memory it claims. Members
# of at most RATIO_FLOOR bytes are not checked: a small member compresses however it likes.
MAX_RATIO = Limit("PLOC_MAX_RATIO", 1100, "to 1")
RATIO_FLOOR = 1 << 20

LIMITS = (MAX_PRIMITIVES, MAX_VERTICES, MAX_LINE_BYTES, MAX_ARCHIVE_MEMBERS, MAX_INFLATED_BYTES,
          MAX_META_BYTES, MAX_JSON_BYTES, MAX_NESTING_DEPTH, MAX_HEADER_BYTES, MAX_FRAMES, MAX_PAPER_TIES,
          MAX_SOURCE_BYTES, MAX_RATIO)

