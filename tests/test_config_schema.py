"""One Config: the same fields, types, defaults, ranges, spellings and messages in Python, C++,
GLSL and Rust.

reference/spec/schema/config.py is the table. Python's `Config` is made from it; the C++ header
(gpu/cuda/include/ploc/config_schema.h) and the debugger's module (viz/egui/src/schema.rs) are
generated from it (tests/test_schemas.py holds them current). These tests read each copy back
and hold its types, defaults, ranges and messages to the table, and try the ranges at their
edges, so a copy that drifted, or a generator that drops a property, is named here.
"""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path

import pytest

from ploc.reference.spec.config import Config
from ploc.reference.spec.errors import ConfigError
from ploc.reference.spec.schema import config as schema

ROOT = Path(__file__).resolve().parents[1]
HEADER = (ROOT / "gpu/cuda/include/ploc/config_schema.h").read_text()
RUST = (ROOT / "viz/egui/src/schema.rs").read_text()
OLD_SPELLINGS = ("grow_warmup", "morton_nonflat", "tie_rule")
OLD_OUTSIDE_PYTHON = ("max_leaf_size",)  # Python's Config.max_leaf_size is a derived property, not a field
CXX_TYPES = {"int": "int32_t", "choice": "int32_t", "float32": "float", "bool": "bool", "leaves": "int32_t"}
RUST_TYPES = {"int": "usize", "choice": "u32", "float32": "f64", "bool": "bool", "enum": "String", "leaves": "String"}


def test_python_config_has_the_tables_fields_types_and_defaults():
    fields = dataclasses.fields(Config)
    assert [f.name for f in fields] == [f.name for f in schema.FIELDS]
    for got, row in zip(fields, schema.FIELDS):
        assert got.default == row.default and got.type is type(row.default), row.name
        assert row.name in Config.__doc__ and row.help in Config.__doc__
    assert Config().to_json() == {f.name: f.default for f in schema.FIELDS}


def test_every_row_is_complete():
    for f in schema.FIELDS:
        assert f.kind in CXX_TYPES or f.kind == "enum", f.name
        assert f.message.startswith(f"{f.name} must ") and f.message.count("{value}") == 1, f.name
        if f.kind in ("int", "leaves"):
            assert f.minimum is not None and f.maximum is not None and f.maximum <= schema.INT32_MAX, f.name
        if f.kind in ("enum", "choice"):
            assert f.default in f.choices and len(set(f.choices)) == len(f.choices), f.name
        assert f.help and f.doc and not f.help.endswith("."), f.name


@pytest.mark.parametrize("field", [f for f in schema.FIELDS if f.kind in ("int", "leaves")], ids=lambda f: f.name)
def test_integer_ranges_hold_at_their_edges(field):
    """minimum and maximum are accepted, one past either is refused with the table's words."""
    for good in (field.minimum, field.maximum):
        assert getattr(Config(**{field.name: good}), field.name) in (good, str(good))
    for bad in (field.minimum - 1, field.maximum + 1):
        with pytest.raises(ConfigError) as refused:
            Config(**{field.name: bad})
        assert str(refused.value) == field.refusal(bad)


@pytest.mark.parametrize("field", [f for f in schema.FIELDS if f.kind == "float32"], ids=lambda f: f.name)
def test_float32_fields_are_positive_and_finite_in_float32(field):
    for good in (1e-45, 0.1, 3.4028235e38, 3):
        Config(**{field.name: good})
    for bad in (0.0, -0.0, -1.0, 1e-46, 3.5e38, math.inf, math.nan, True, "1"):
        with pytest.raises(ConfigError, match=re.escape(field.refusal(bad))):
            Config(**{field.name: bad})


def test_enum_and_choice_fields_refuse_everything_else():
    for field in schema.FIELDS:
        if field.kind in ("enum", "choice"):
            for value in field.choices:
                assert getattr(Config(**{field.name: value}), field.name) == value
            for bad in ("other", field.choices[0] + field.choices[-1], None):
                with pytest.raises(ConfigError) as refused:
                    Config(**{field.name: bad})
                assert str(refused.value) == field.refusal(bad)


def test_the_rules_refuse_their_combination_and_nothing_less():
    for rule in schema.RULES:
        with pytest.raises(ConfigError, match=re.escape(rule.message)):
            Config(**dict(rule.when))
        for name, value in rule.when:  # each value alone is a valid Config
            Config(**{name: value})


def _cxx_members() -> dict[str, tuple[str, str]]:
    body = re.search(r"#define PLOC_CONFIG_MEMBERS \\\n(.*?)\n\n", HEADER, re.S).group(1)
    return {name: (ctype, default) for ctype, name, default in re.findall(r"^\s+([\w:]+) (\w+) = ([^;]+);", body, re.M)}


def _cxx_default(field: schema.Field) -> str:
    if field.kind == "enum":
        return f"{''.join(p.capitalize() for p in field.name.split('_'))}::{field.default}"
    if field.kind == "bool":
        return str(field.default).lower()
    if field.kind == "float32":
        return f"{float(field.default)!r}f"
    return str(schema.code(field, field.default))


def test_cpp_members_have_the_tables_types_and_defaults():
    members = _cxx_members()
    assert list(members) == [f.name for f in schema.FIELDS]
    for f in schema.FIELDS:
        ctype = "".join(p.capitalize() for p in f.name.split("_")) if f.kind == "enum" else CXX_TYPES[f.kind]
        assert members[f.name] == (ctype, _cxx_default(f)), f.name
    listed = re.search(r"#define PLOC_CONFIG_FIELDS\(X\) \\\n(.*?)\n\n", HEADER, re.S).group(1)
    assert re.findall(r"X\((\w+), (\w+)\)", listed) == [(f.name, f.kind.upper()) for f in schema.FIELDS]


def test_cpp_messages_ranges_and_spellings_are_the_tables():
    for f in schema.FIELDS:
        before, after = f.message.split("{value}")
        refuse = re.search(rf"void refuse_{f.name}\(const std::string& shown\) {{\n\s+throw std::invalid_argument"
                           rf"\((.*)\);", HEADER).group(1)
        assert refuse == f'"{before}" + shown' + (f' + "{after}"' if after else ""), f.name
        if f.kind in ("int", "leaves"):
            assert f"v >= {f.minimum} && v <= {f.maximum}" in HEADER, f.name
        if f.kind == "choice":
            assert f"valid_{f.name}(int64_t v) {{ return {' || '.join(f'v == {c}' for c in f.choices)}; }}" in HEADER
        if f.kind == "enum":
            enum = "".join(p.capitalize() for p in f.name.split("_"))
            body = re.search(rf"enum class {enum} : int32_t {{(.*?)}};", HEADER, re.S).group(1)
            assert re.findall(r"(\w+) = (\d+),", body) == [(v, str(i)) for i, v in enumerate(f.choices)]
    for rule in schema.RULES:
        assert f'throw std::invalid_argument("{rule.message}")' in HEADER
    assert f"kGrowWarmup = {schema.GROW_WARMUP};" in HEADER and f"kLeavesAdaptive = {schema.LEAVES_ADAPTIVE};" in HEADER


def test_the_native_module_has_the_tables_defaults_and_round_trips_every_value():
    from conftest import require_execution

    require_execution("native")
    from ploc.gpu.cuda import native

    module = native.native_module()
    assert list(module.Config.FIELDS) == [f.name for f in schema.FIELDS]
    cxx = module.Config()
    assert {f.name: getattr(cxx, f.name) for f in schema.FIELDS} == Config().to_json()
    assert repr(cxx) == repr(Config())
    for config in (Config(radius=3, ties="paper", leaves="adaptive", morton_bits=63, c_t=1.5, c_i=0.25,
                          radius_schedule="grow", morton_extended=True),
                   Config(radius=schema.INT32_MAX, leaves=str(schema.INT32_MAX), morton_axes="nonflat")):
        converted = native.cxx_config(module, config)
        assert {f.name: getattr(converted, f.name) for f in schema.FIELDS} == config.to_json()
        assert repr(converted) == repr(config)


def test_rust_config_has_the_tables_fields_types_defaults_and_messages():
    body = re.search(r"pub struct Config \{(.*?)\n\}", RUST, re.S).group(1)
    assert re.findall(r"pub (\w+): (\w+),", body) == [(f.name, RUST_TYPES[f.kind]) for f in schema.FIELDS]
    parse = re.search(r"let config = Config \{(.*?)\n    \};", RUST, re.S).group(1)
    for f in schema.FIELDS:
        line = re.search(rf"^\s+{f.name}: config_(\w+)\((.*)\)\?", parse, re.M)
        assert line, f.name
        args = line.group(2)
        assert f'"{f.message}"' in args and f'"{f.name}"' in args, f.name
        default = f'"{f.default}"' if isinstance(f.default, str) else (str(f.default).lower() if f.kind == "bool"
                                                                        else repr(f.default))
        assert f", {default}, " in args, f"{f.name}: default {default} not in {args}"
        if f.kind in ("int", "leaves"):
            assert f", {f.minimum}, {f.maximum}, " in args, f.name
    for f in schema.FIELDS:
        if f.kind in ("enum", "choice"):
            values = ", ".join(f'"{c}"' if isinstance(c, str) else str(c) for c in f.choices)
            assert f"pub const {f.name.upper()}: [" in RUST and f"= [{values}];" in RUST, f.name
    assert f"pub const GROW_WARMUP: usize = {schema.GROW_WARMUP};" in RUST


def test_no_old_spelling_survives_in_any_execution():
    suffixes = {".h", ".cpp", ".inl", ".cu", ".cuh", ".glsl", ".comp", ".py", ".rs"}
    sources = [p for p in (ROOT / "gpu").rglob("*") if p.suffix in suffixes]
    sources += list((ROOT / "viz/egui/src").rglob("*.rs"))
    for path in sources:
        text = path.read_text()
        for old in OLD_SPELLINGS + (OLD_OUTSIDE_PYTHON if path.suffix != ".py" else ()):
            assert not re.search(rf"\b{old}\b", text), f"{path.relative_to(ROOT)} still says {old!r}"


def test_glsl_uniforms_that_carry_config_values_are_named_after_its_fields():
    uniforms = set()
    for path in (ROOT / "gpu/gl/shaders").glob("*"):
        uniforms |= set(re.findall(r"uniform\s+\w+\s+(\w+)\s*;", path.read_text()))
    from ploc.gpu.gl.uniforms import UNIFORMS, config_uniforms

    carried = set(config_uniforms(Config()))  # the fields the GL host sets as uniforms, by field name
    assert carried == set(UNIFORMS) and carried <= set(schema.BY_NAME)
    assert carried <= uniforms, f"set but never declared in a shader: {sorted(carried - uniforms)}"
    assert not {"paper_ties", "max_leaf", "c_t_bits", "c_i_bits"} & uniforms, "an old uniform spelling survives"
