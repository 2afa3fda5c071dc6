"""A griffe extension for the API pages: keep the layout of PLOC Lab's plain-text docstrings.

The docstrings here are written to be read in a terminal: aligned columns (`radius:  search
radius ...`), formulas on their own lines, continuation lines indented under a field. Markdown
would join such a paragraph into one line, so every paragraph that carries layout (a line that
starts indented, or text aligned with runs of spaces) becomes a preformatted block; prose
paragraphs, and blocks already indented as Markdown code, stay as they are.
"""

from __future__ import annotations

import re

import griffe

ALIGNED = re.compile(r"\S {2,}\S")


def laid_out(block: list[str]) -> bool:
    if all(line.startswith("    ") for line in block):
        return False  # already a Markdown code block
    return any(line[:1].isspace() for line in block[1:]) or any(ALIGNED.search(line) for line in block)


def relayout(text: str) -> str:
    out, block = [], []

    def flush() -> None:
        if block:
            out.extend(["```text", *block, "```"] if laid_out(block) else block)
            block.clear()

    for line in text.splitlines():
        if line.strip():
            block.append(line)
        else:
            flush()
            out.append("")
    flush()
    return "\n".join(out)


class PlainTextLayout(griffe.Extension):
    def on_object(self, *, obj, **kwargs) -> None:
        if obj.docstring is not None and "```" not in obj.docstring.value:
            obj.docstring.value = relayout(obj.docstring.value)
