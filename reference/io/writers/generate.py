"""The array table of the C++ trace writer, generated from the trace schema (reference/spec/schema/trace.py).

The header is written by hand except between its BEGIN/END GENERATED ARRAYS lines; `make schemas`
(reference/tools/schemas) rewrites that part, and its test fails when the committed header differs.
"""

from __future__ import annotations

import re
from pathlib import Path

from ploc.reference.spec.schema import trace as schema

CPP_HEADER = Path(__file__).resolve().parent / "cpp" / "ploc_trace.h"
BEGIN = "// BEGIN GENERATED ARRAYS"
END = "// END GENERATED ARRAYS"


def table_arrays():
    """The one place the writers' tables come from: the schema's arrays."""
    return schema.ARRAYS


def cpp_table() -> str:
    rows = []
    for a in table_arrays():
        shape = ", ".join(str(d) for d in a.shape)
        rows.append(f'    {{"{a.name}", "{a.dtype}", "({shape})"}},')
    return "\n".join([f"inline constexpr ArraySpec kArrays[] = {{", *rows, "};",
                      f"inline constexpr int kFormatVersion = {schema.VERSION};"])


def splice(text: str, table: str) -> str:
    pattern = re.compile(rf"({re.escape(BEGIN)}[^\n]*\n).*?({re.escape(END)})", re.S)
    if not pattern.search(text):
        raise ValueError(f"{CPP_HEADER}: no {BEGIN} ... {END} section")
    return pattern.sub(lambda m: m.group(1) + table + "\n" + m.group(2), text, count=1)


def cpp_header() -> str:
    """The header as it should be: the hand-written text with the generated table spliced in."""
    return splice(CPP_HEADER.read_text(), cpp_table())


if __name__ == "__main__":
    CPP_HEADER.write_text(cpp_header())
    print(f"wrote {CPP_HEADER}")
