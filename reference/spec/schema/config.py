"""The Config schema: every build parameter once, with its type, default, range, spellings, help
and the words an execution uses to refuse a bad value.

`reference/spec/config.py` builds the Python `Config` from `FIELDS` and `RULES`; `make schemas`
(reference/tools/schemas) writes the C++ header `gpu/cuda/include/ploc/config_schema.h`, the
debugger's `viz/egui/src/schema.rs` and takes the CLI options from here, so a field added here
reaches every language, and an execution that does not implement it refuses it by name (its
`supports` in reference/tools/executions.py, gpu/gl/uniforms.py REFUSED).

Kinds, and how every language stores the value (the int32 "code" is what C++ and GLSL carry):

    int      an integer in [minimum, maximum]                     int32
    choice   an integer out of `choices` (e.g. 30 or 63 bits)     int32, the value itself
    enum     a string out of `choices`                            int32, its index in `choices`
    float32  a positive finite number, rounded to float32 once    float
    bool     True or False                                        bool
    leaves   "1", "adaptive" or a maximum leaf size k >= 1         int32: LEAVES_ADAPTIVE or k

`message` is the one sentence every execution raises for a bad value; "{value}" stands for the
value as Python's repr writes it (42, 'text', -1.0, nan).
"""

from __future__ import annotations

from dataclasses import dataclass

INT32_MAX = 2**31 - 1
LEAVES_ADAPTIVE = 0  # the int32 code of leaves = "adaptive" (a leaf size is >= 1)
GROW_WARMUP = 3      # radius_schedule "grow": iterations 0 .. GROW_WARMUP-1 search with radius 1


@dataclass(frozen=True)
class Field:
    name: str
    kind: str
    default: object
    help: str                     # one line: the CLI option's help and each copy's comment
    doc: str                      # what the value costs and buys (Config's docstring)
    message: str                  # the refusal; "{value}" is the value's Python repr
    choices: tuple = ()
    minimum: int | None = None
    maximum: int | None = None
    options: tuple[str, ...] = ()  # the CLI's spellings; empty: --name-with-dashes
    auto: str = ""                 # non-empty: the CLI also takes "auto" (the build plan chooses), and why

    @property
    def cli_options(self) -> tuple[str, ...]:
        return self.options or ("--" + self.name.replace("_", "-"),)

    def refusal(self, value) -> str:
        return self.message.replace("{value}", repr(value))


@dataclass(frozen=True)
class Rule:
    """Values of several fields that do not go together: refused when every `when` pair holds."""

    when: tuple[tuple[str, object], ...]
    message: str


FIELDS: tuple[Field, ...] = (
    Field("radius", "int", 14, "search radius r: cluster i looks at clusters i-r .. i+r",
          "Larger r costs O(r) more distance evaluations per cluster per iteration and buys a lower SAH "
          "cost (the paper's default is 14; r >= n - 1 is exact agglomerative clustering for tie-free scenes).",
          "radius must be an integer >= 1 and <= 2147483647, got {value}", minimum=1, maximum=INT32_MAX,
          options=("--radius", "-r")),
    Field("ties", "enum", "robust", "tie rule among equal distances",
          "\"robust\": equal distances go to the nearer offset, then even i prefers i+1 and odd i prefers "
          "i-1 (copies of one triangle finish in ~log2 N iterations). \"paper\": the lowest index wins "
          "(the original code; N-1 iterations for N copies).",
          "ties must be one of robust, paper, got {value}", choices=("robust", "paper")),
    Field("leaves", "leaves", "1", "1 (binary tree), adaptive (SAH collapse) or a maximum leaf size k",
          "\"1\" keeps one primitive per leaf (the binary tree, no collapsing); \"adaptive\" collapses "
          "subtrees bottom-up by SAH (c_I·SA·n < c_T·SA + C(L) + C(R)); an integer k >= 2 collapses every "
          "subtree of at most k primitives.",
          "leaves must be 1, 'adaptive' or a maximum leaf size >= 1 and <= 2147483647, got {value}", minimum=1, maximum=INT32_MAX),
    Field("morton_bits", "choice", 30, "Morton code bits",
          "30 (10 bits per axis) or 63 (21 bits per axis). 63 bits cost twice the sort key width and buy "
          "fewer code collisions on large or very non-uniform scenes.",
          "morton_bits must be 30 or 63, got {value}", choices=(30, 63), options=("--morton",),
          auto="63 when many primitives crowd 30-bit cells"),
    Field("c_t", "float32", 3.0, "SAH cost of a traversal step (the collapse's c_T)",
          "The SAH constants c_t, c_i: cost of a traversal step and of a primitive intersection, rounded "
          "to float32 as every execution evaluates them.",
          "c_t must be a positive finite number, got {value}"),
    Field("c_i", "float32", 2.0, "SAH cost of a primitive intersection (the collapse's c_I)",
          "See c_t.", "c_i must be a positive finite number, got {value}"),
    Field("radius_schedule", "enum", "fixed", "fixed: every iteration searches with radius; grow: from 1 up",
          "\"fixed\": every iteration searches with `radius`. \"grow\": radius 1 for the first GROW_WARMUP "
          "iterations, then one more per iteration up to `radius` (radius_at). The first iterations hold the "
          "most clusters and merge most of them even with r = 1, so this saves most of the search cost; it "
          "buys time and may cost SAH (docs/benchmarks.md measures it).",
          "radius_schedule must be one of fixed, grow, got {value}", choices=("fixed", "grow")),
    Field("morton_extended", "bool", False, "extended Morton codes (box sizes interleaved into the code)",
          "False: plain Morton codes. True: extended Morton codes (Vinkler, Bittner and Havran, HPG 2017): "
          "bits of each box's size are interleaved into the code (morton.py), same code width, fewer "
          "spatial bits. Costs nothing at build time; may buy SAH on scenes mixing large and small primitives.",
          "morton_extended must be true or false, got {value}"),
    Field("morton_axes", "enum", "all", "nonflat leaves axes whose centroids do not spread out of the codes",
          "\"all\": every axis gets morton_bits // 3 bits. \"nonflat\": an axis whose centroids do not spread "
          "(scale 0, e.g. a planar scene) is left out and its bits go to the other axes (morton.py). Costs "
          "nothing; buys finer codes on flat scenes. Not combined with morton_extended (which lays out the "
          "bits differently).",
          "morton_axes must be one of all, nonflat, got {value}", choices=("all", "nonflat"),
          auto="the same as nonflat"),
)

RULES: tuple[Rule, ...] = (
    Rule((("morton_axes", "nonflat"), ("morton_extended", True)),
         "morton_axes='nonflat' does not combine with morton_extended"),
)

BY_NAME = {f.name: f for f in FIELDS}
UNKNOWN_FIELDS = "unknown config fields: {names}"  # Config.from_json: {names} joined by ", "


def leaves_code(value: str) -> int:
    """The int32 code of a canonical leaves string: LEAVES_ADAPTIVE or the maximum leaf size."""
    return LEAVES_ADAPTIVE if value == "adaptive" else int(value)


def code(field: Field, value) -> int | float | bool:
    """The value as C++ and GLSL carry it (the table of kinds above)."""
    if field.kind == "enum":
        return field.choices.index(value)
    if field.kind == "leaves":
        return leaves_code(value)
    return value
