"""Draw the layer picture of docs/architecture.md from the real import graph (not by hand).

    .venv/bin/python docs/tools/layers.py            rewrite the picture in docs/architecture.md
    .venv/bin/python docs/tools/layers.py --check    exit 1 if the committed picture is stale

grimp (import-linter's graph) parses every module of the `ploc` packages, including imports inside
functions; each module is assigned to its layer (the packages of pyproject.toml's layers contract,
top to bottom), and every pair of packages with an import between them is drawn. An arrow pointing up would be a
broken contract: the picture draws what is, and tests/test_layers.py fails when it changes
without being regenerated.
"""

from __future__ import annotations

import argparse
import sys
from collections import Counter
from pathlib import Path

import grimp

ROOT = Path(__file__).resolve().parents[2]
PAGE = ROOT / "docs" / "architecture.md"
START, END = "<!-- layers:start (docs/tools/layers.py) -->", "<!-- layers:end -->"

# Top to bottom, as pyproject.toml's layers contract; gpu's two executions and viz share a layer.
LAYERS = (
    ("cli", ("ploc.reference.cli",), "reference/cli/", "the `ploc` command and the programs beside it"),
    ("lessons", ("ploc.lessons",), "lessons/", "lessons, exercises and their checker"),
    ("executions, viz", ("ploc.gpu.cuda", "ploc.gpu.gl", "ploc.gpu", "ploc.viz"), "gpu/, viz/",
     "CUDA/native and GL builds; matplotlib, pyvista, rerun views"),
    ("tools", ("ploc.reference.tools",), "reference/tools/", "build plan, registry, loaders, baselines, metrics, verify, bench"),
    ("io", ("ploc.reference.io",), "reference/io/", "the file boundary: limits, files, signals, archives"),
    ("spec", ("ploc.reference.spec",), "reference/spec/", "the specification and the data model: numpy only"),
)


def unit_of(module: str) -> str | None:
    """The package a module is counted under: a gpu execution apart from the other, else its layer."""
    for prefix in ("ploc.gpu.cuda", "ploc.gpu.gl", "ploc.viz"):
        if module == prefix or module.startswith(prefix + "."):
            return prefix
    for name, packages, _, _ in LAYERS:
        if any(module == p or module.startswith(p + ".") for p in packages):
            return packages[0] if name != "executions, viz" else "ploc.gpu"
    return None


def layer_of(unit: str) -> int:
    for i, (_, packages, _, _) in enumerate(LAYERS):
        if any(unit == p or unit.startswith(p + ".") for p in packages):
            return i
    raise KeyError(unit)


def import_counts() -> Counter:
    graph = grimp.build_graph("ploc", cache_dir=None)
    counts: Counter = Counter()
    for importer in graph.modules:
        a = unit_of(importer)
        for imported in graph.find_modules_directly_imported_by(importer):
            b = unit_of(imported)
            if a and b and a != b:
                counts[a, b] += 1
    return counts


def picture(counts: Counter) -> str:
    units = sorted({u for pair in counts for u in pair}, key=lambda u: (layer_of(u), u))
    width = max(len(u) for u in units)
    lines = ["```", "layer (top imports bottom)   package" + " " * (width - 7) + "   imports (from the graph)"]
    for u in units:
        layer = LAYERS[layer_of(u)][0]
        out = sorted(((b, n) for (a, b), n in counts.items() if a == u), key=lambda x: (layer_of(x[0]), x[0]))
        arrows = ", ".join(b.removeprefix("ploc.") for b, _ in out) or "(nothing of ours)"
        lines.append(f"{layer:<28} {u:<{width}}   -> {arrows}")
    upward = [(a, b) for (a, b) in counts if layer_of(b) < layer_of(a)]
    lines.append("")
    lines.append("Every arrow points down a layer." if not upward
                 else "UPWARD (a broken contract): " + ", ".join(f"{a} -> {b}" for a, b in sorted(upward)))
    lines.append("```")
    return "\n".join(lines)


def render() -> str:
    page = PAGE.read_text()
    if START not in page or END not in page:
        raise SystemExit(f"{PAGE}: the markers {START!r} and {END!r} are missing")
    head, rest = page.split(START, 1)
    _, tail = rest.split(END, 1)
    return head + START + "\n" + picture(import_counts()) + "\n" + END + tail


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--check", action="store_true", help="exit 1 if docs/architecture.md's picture is stale")
    args = p.parse_args(argv)
    new = render()
    if args.check:
        if new != PAGE.read_text():
            print(f"{PAGE}: the layer picture is stale; run `make schemas` (docs/tools/layers.py)")
            return 1
        return 0
    PAGE.write_text(new)
    return 0


if __name__ == "__main__":
    sys.exit(main())
