"""Lesson 11: the nearest-neighbour search as a compute shader, and how its check works.

Runs the GL build (GLSL compute shaders through moderngl; Mesa's llvmpipe where there is no GPU)
and the reference on the teaching scene and shows their traces agree; then shows what the driver
compiles for the search (the shader with its #includes expanded and the host's #defines), which
is why a compile error has to be mapped back to the learner's own line; and lists the runs the
checker makes. Run it with `ploc lesson run 11`.
"""

from __future__ import annotations

from collections import Counter

from ploc.reference import Config, build, load_scene
from ploc.reference.spec.compare import compare_traces


def gl_against_reference(scene_name: str = "builtin:teaching", radius: int = 3) -> None:
    scene, config = load_scene(scene_name), Config(radius=radius)
    reference = build(scene, config, impl="vectorized", record=True)
    gl = build(scene, config, impl="gl", record=True)
    same = compare_traces(reference.trace, gl.trace) is None
    print(f"{scene_name}, r = {radius}: the GL build ran {gl.output.iterations} iterations; its trace is "
          f"{'identical to' if same else 'NOT identical to'} the reference's (digest {gl.bvh.digest()[:16]})")


def compiled_lines() -> None:
    """Where the lines of the compiled search come from."""
    from ploc.gpu.gl.programs import source_lines

    text, origins = source_lines("nearest_neighbours.comp", (("WINDOW_CAPACITY", 288),))
    counts = Counter(file for file, _ in origins)
    print(f"the driver compiles {len(origins)} lines for nearest_neighbours.comp:")
    for file, count in counts.items():
        print(f"  {count:4d} lines from {file}")
    first = next(k for k, (file, _) in enumerate(origins) if file == "nearest_neighbours.comp" and k > 0)
    print(f"  line {first + 1} of the compiled text is line {origins[first][1]} of nearest_neighbours.comp")


def checker_runs() -> None:
    from ploc.lessons.lesson11_gpu_exercise.checks import RUNS

    print(f"`ploc lesson check 11 FILE` runs the whole GL build {len(RUNS)} times with your shader:")
    for run in RUNS:
        print(f"  {run}")


def main() -> None:
    gl_against_reference()
    print()
    compiled_lines()
    print()
    checker_runs()


if __name__ == "__main__":
    main()
