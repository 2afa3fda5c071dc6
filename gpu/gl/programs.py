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

`shader_overrides({"nearest_neighbours.comp": text})` replaces a file's text for the builds run
inside it (the GPU lesson's exercise runs the whole build with the learner's shader), and
`source_lines` says which file and line each line of a compiled text came from, so a driver's
error can name the line of the file that holds it.
"""

from __future__ import annotations

import re
from contextlib import contextmanager
from contextvars import ContextVar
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


_overrides: ContextVar[tuple[tuple[str, str], ...]] = ContextVar("shader_overrides", default=())


@contextmanager
def shader_overrides(sources: dict[str, str]):
    """Within this block, shader file `name` reads as `sources[name]` instead of shaders/name."""
    token = _overrides.set(tuple(sorted({**dict(_overrides.get()), **sources}.items())))
    try:
        yield
    finally:
        _overrides.reset(token)


def _text(name: str) -> str:
    overrides = dict(_overrides.get())
    return overrides[name] if name in overrides else _read(name)


def source_lines(name: str, defines: tuple[tuple[str, object], ...] = ()) -> tuple[str, list[tuple[str, int]]]:
    """The full GLSL text of shader `name` (includes expanded, `defines` set after #version), and
    for each of its lines the (file, line number) it came from; added lines name "<defines>"."""
    seen: set[str] = set()
    lines: list[str] = []
    origins: list[tuple[str, int]] = []

    def expand(part: str) -> None:
        for number, line in enumerate(_text(part).split("\n"), 1):
            match = _INCLUDE.match(line)
            if match is None:
                lines.append(line)
                origins.append((part, number))
            elif match.group(1) not in seen:
                seen.add(match.group(1))
                lines.append(f"// ---- {match.group(1)}")
                origins.append((part, number))
                expand(match.group(1))
                lines.append(f"// ---- end of {match.group(1)}")
                origins.append((part, number))

    expand(name)
    if not lines[0].startswith("#version"):
        raise ValueError(f"GL shader {name} must start with #version")
    added = [f"#define {key} {value}" for key, value in GLSL_CONSTANTS + tuple(defines)]
    return ("\n".join(lines[:1] + added + lines[1:]),
            origins[:1] + [("<defines>", k + 1) for k in range(len(added))] + origins[1:])


def source(name: str, defines: tuple[tuple[str, object], ...] = ()) -> str:
    """The full GLSL text of shader `name` with its includes expanded and `defines` set."""
    return source_lines(name, defines)[0]


class Programs:
    """Compiled programs of one context, by (shader, defines)."""

    def __init__(self, ctx) -> None:
        self.ctx = ctx
        self._cache: dict[tuple, object] = {}

    def get(self, name: str, **defines):
        key = (name, tuple(sorted(defines.items())), _overrides.get())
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
