"""The compute shaders in shaders/: `.comp` files named by their PLOC step, sharing `.glsl` snippets.

A shader's name starts with the step it does (ploc.reference.spec.steps: boxes_centroids.comp,
morton_codes.comp, nearest_neighbours.comp, mutual_merges_scan.comp, compaction.comp, collapse_*),
or with a HELPER_PREFIXES prefix for the building blocks several steps use (the radix sort, the
prefix scan); tests/test_gl_steps.py holds every file to that.

Core GLSL has no #include, so the host expands `#include "name.glsl"` lines (each file once) and
puts compile-time `#define`s right after `#version`: first the Config's enum constants
(uniforms.GLSL_CONSTANTS, e.g. TIES_PAPER), then the shader's own. Programs are compiled once per
context and set of defines, so a build pays for compilation only the first time a process uses
a shader.
"""

from __future__ import annotations

import re
from functools import lru_cache
from pathlib import Path

from ploc.gpu.gl.uniforms import GLSL_CONSTANTS

SHADERS = Path(__file__).with_name("shaders")
HELPER_PREFIXES = ("radix_", "scan_")  # the sort's radix passes (sort.py), the generic prefix scan (scan.py)
_INCLUDE = re.compile(r'^\s*#include\s+"([^"]+)"\s*$', re.M)


@lru_cache(maxsize=None)
def _read(name: str) -> str:
    path = SHADERS / name
    if not path.is_file():
        raise FileNotFoundError(f"GL shader {name} not found in {SHADERS}")
    return path.read_text()


def source(name: str, defines: tuple[tuple[str, object], ...] = ()) -> str:
    """The full GLSL text of shader `name` with its includes expanded and `defines` set."""
    seen: set[str] = set()

    def expand(text: str) -> str:
        def include(match: re.Match) -> str:
            part = match.group(1)
            if part in seen:
                return ""
            seen.add(part)
            return f"// ---- {part}\n{expand(_read(part))}\n// ---- end of {part}"
        return _INCLUDE.sub(include, text)

    text = expand(_read(name))
    version, _, body = text.partition("\n")
    if not version.startswith("#version"):
        raise ValueError(f"GL shader {name} must start with #version")
    lines = "".join(f"#define {key} {value}\n" for key, value in GLSL_CONSTANTS + tuple(defines))
    return f"{version}\n{lines}{body}"


class Programs:
    """Compiled programs of one context, by (shader, defines)."""

    def __init__(self, ctx) -> None:
        self.ctx = ctx
        self._cache: dict[tuple, object] = {}

    def get(self, name: str, **defines):
        key = (name, tuple(sorted(defines.items())))
        program = self._cache.get(key)
        if program is None:
            text = source(name, key[1])
            try:
                program = self.ctx.compute_shader(text)
            except Exception as e:
                raise RuntimeError(f"GL shader {name} {dict(key[1])} failed to compile: {e}") from e
            program.ploc_name = name
            program.ploc_source = text
            self._cache[key] = program
        return program
