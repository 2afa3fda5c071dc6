"""One Config: the same fields, spelled the same, in Python, C++, GLSL and Rust.

ploc/reference/spec/config.py is the schema. The C++ `ploc::Config` (gpu/cuda/include/ploc/config.h)
and the debugger's `Config` (viz/egui/src/trace.rs) have exactly its fields; enum values keep
Python's spellings; the GLSL uniforms that carry Config values are named after its fields. Adding
an option is one change per execution, and this test names the one that was missed.
"""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

from ploc.reference.spec import config as config_module
from ploc.reference.spec.config import Config

ROOT = Path(__file__).resolve().parents[1]
FIELDS = [f.name for f in dataclasses.fields(Config)]
OLD_SPELLINGS = ("grow_warmup", "morton_nonflat", "tie_rule")
OLD_OUTSIDE_PYTHON = ("max_leaf_size",)  # Python's Config.max_leaf_size is a derived property, not a field


def struct_fields(source: str, pattern: str, member: str) -> list[str]:
    body = re.search(pattern, source, re.S)
    assert body, f"no {pattern!r}"
    return re.findall(member, body.group(1), re.M)


def test_cpp_config_has_pythons_fields():
    source = (ROOT / "gpu/cuda/include/ploc/config.h").read_text()
    fields = struct_fields(source, r"struct Config \{(.*?)\n\};", r"^\s+[\w:<>]+ (\w+) = [^;]+;")
    assert fields == FIELDS


def test_cpp_enums_keep_pythons_spellings():
    source = (ROOT / "gpu/cuda/include/ploc/config.h").read_text()
    for enum, values in (("Ties", config_module.TIE_RULES), ("RadiusSchedule", config_module.RADIUS_SCHEDULES),
                         ("MortonAxes", config_module.MORTON_AXES)):
        body = re.search(rf"enum class {enum}[^{{]*\{{([^}}]*)\}}", source)
        assert body, f"no enum class {enum}"
        names = re.sub(r"//[^\n]*", "", body.group(1))
        assert [v.strip().split("=")[0].strip() for v in names.split(",") if v.strip()] == list(values)
    assert f"kGrowWarmup = {config_module.GROW_WARMUP}" in source


def test_rust_config_has_pythons_fields():
    source = (ROOT / "viz/egui/src/trace.rs").read_text()
    fields = struct_fields(source, r"pub struct Config \{(.*?)\n\}", r"^\s+pub (\w+):")
    assert fields == FIELDS


def test_no_old_spelling_survives_in_any_execution():
    sources = [*(ROOT / "gpu").rglob("*.h"), *(ROOT / "gpu").rglob("*.cpp"), *(ROOT / "gpu").rglob("*.inl"),
               *(ROOT / "gpu").rglob("*.cu"), *(ROOT / "gpu").rglob("*.cuh"), *(ROOT / "gpu").rglob("*.glsl"),
               *(ROOT / "gpu").rglob("*.comp"), *(ROOT / "gpu").rglob("*.py"), *(ROOT / "viz/egui/src").rglob("*.rs")]
    for path in sources:
        text = path.read_text()
        for old in OLD_SPELLINGS + (OLD_OUTSIDE_PYTHON if path.suffix != ".py" else ()):
            assert not re.search(rf"\b{old}\b", text), f"{path.relative_to(ROOT)} still says {old!r}"


def test_glsl_uniforms_that_carry_config_values_are_named_after_its_fields():
    uniforms = set()
    for path in (ROOT / "gpu/gl/shaders").glob("*"):
        uniforms |= set(re.findall(r"uniform\s+\w+\s+(\w+)\s*;", path.read_text()))
    from ploc.gpu.gl.uniforms import config_uniforms

    carried = set(config_uniforms(Config()))  # the fields the GL host sets as uniforms, by field name
    assert carried and carried <= set(FIELDS)
    assert carried <= uniforms, f"set but never declared in a shader: {sorted(carried - uniforms)}"
    assert not {"paper_ties", "max_leaf", "c_t_bits", "c_i_bits"} & uniforms, "an old uniform spelling survives"
