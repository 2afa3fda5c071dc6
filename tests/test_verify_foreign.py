"""Foreign implementations through `ploc verify`, the C++ trace writer read back by every reader.

tests/foreign/ploc_plain.cpp is a plain C++ PLOC written as an outsider would (its own Morton
codes, std::sort, float64 distances in input coordinates, the paper's tie rule), recording its
run with reference/io/writers/cpp/ploc_trace.h; built with -DBUG_NONMUTUAL or -DBUG_WINDOW it
breaks one rule in a rare case and says on stderr where ("bug: iteration K slot I"). verify must
pass the plain one at level 3, say why it is not level 4, and name each bug's iteration and slot.
tests/foreign/copy_trace.cpp re-writes a PLOC Lab trace through the header (whole arrays, a
chunked one, iterations one by one, the C ABI), which the strict readers must read back identical.
The programs are built with g++ into build/foreign/, again only when their sources change.
"""

from __future__ import annotations

import hashlib
import os
import json
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from ploc.reference import Config, build, load_scene
from ploc.reference.io import load_trace, save_trace
from ploc.reference.spec.compare import compare_traces
from ploc.reference.tools.verify import read_trace_data, verify

ROOT = Path(__file__).resolve().parents[1]
SOURCES = ROOT / "tests" / "foreign"
HEADER = ROOT / "reference" / "io" / "writers" / "cpp" / "ploc_trace.h"
OUT = ROOT / "build" / "foreign"
VARIANTS = {"plain": [], "nonmutual": ["-DBUG_NONMUTUAL"], "window": ["-DBUG_WINDOW"]}


def compiled(source: str, name: str, flags: list[str]) -> Path:
    """g++ -std=c++17 the program, cached by a hash of its source, the header and the flags."""
    gxx = shutil.which("g++")
    if gxx is None:
        pytest.fail("g++ is needed to build the foreign fixtures (.ci/apt-packages.txt installs it)")
    text = (SOURCES / source).read_bytes() + HEADER.read_bytes() + HEADER.with_name("ploc_trace_c.h").read_bytes() + " ".join(flags).encode()
    binary = OUT / f"{name}-{hashlib.sha256(text).hexdigest()[:12]}"
    if not binary.exists():
        OUT.mkdir(parents=True, exist_ok=True)
        # One temporary name per process: two test workers may build the same program at once, and
        # one must never run a file the other's linker still has open (ETXTBSY).
        tmp = binary.with_name(f"{binary.name}.{os.getpid()}.tmp")
        done = subprocess.run([gxx, "-std=c++17", "-O2", "-Wall", "-Wextra", "-Werror", *flags, f"-I{HEADER.parent}",
                               str(SOURCES / source), "-o", str(tmp)], capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
        os.replace(tmp, binary)
    return binary


@pytest.fixture(scope="module")
def scene_file(tmp_path_factory) -> Path:
    """2000 random boxes as an (N, 2, 3) .npy: the C++ program's input and verify's SCENE (on these
    both bugs fire, the non-mutual one in iteration 19 of 27)."""
    rng = np.random.default_rng(5)
    centre, size = rng.random((2000, 3), dtype=np.float32) * 10, rng.random((2000, 3), dtype=np.float32) * 0.3
    path = tmp_path_factory.mktemp("foreign") / "boxes.npy"
    np.save(path, np.stack([centre - size, centre + size], axis=1).astype(np.float32))
    return path


@pytest.fixture(scope="module")
def runs(scene_file) -> dict:
    """Each variant's trace and the place its bug first changed the run (None for the plain one)."""
    out = {}
    for name, flags in VARIANTS.items():
        trace = scene_file.parent / f"{name}.trace"
        done = subprocess.run([str(compiled("ploc_plain.cpp", f"ploc_{name}", flags)), str(scene_file), str(trace), "8"],
                              capture_output=True, text=True, timeout=120)
        assert done.returncode == 0, done.stderr
        bug = re.search(r"bug: iteration (\d+) slot (\d+)", done.stderr)
        out[name] = (trace, tuple(map(int, bug.groups())) if bug else None)
    return out


def ploc_verify(*args) -> subprocess.CompletedProcess:
    return subprocess.run([str(ROOT / ".venv" / "bin" / "ploc"), "verify", *map(str, args)], capture_output=True, text=True,
                          timeout=300)


def test_the_plain_implementation_is_ploc_but_not_the_specification(runs, scene_file):
    trace, bug = runs["plain"]
    assert bug is None
    done = ploc_verify(trace, scene_file, "--json")
    assert done.returncode == 0, done.stdout + done.stderr
    report = json.loads(done.stdout)
    assert (report["claimed"], report["reached"], report["violation"]) == (3, 3, None)
    assert [r["status"] for r in report["levels"]] == ["pass", "pass", "pass", "fail"]
    why = report["levels"][3]["violation"]
    assert why["rule"] == "morton.codes" and why["primitive"] == 0  # its own codes: the first choice that differs
    assert any("distance float64" in note for note in report["notes"])
    text = ploc_verify(trace, scene_file)
    assert text.returncode == 0 and "conforms to level 3" in text.stdout and "not level 4, first difference [morton.codes]" in text.stdout
    assert ploc_verify(trace, scene_file, "--level", "4").returncode == 1


@pytest.mark.parametrize("variant,rule", [("nonmutual", "merge.mutual"), ("window", "nn.minimum")])
def test_a_broken_variant_is_named_at_its_iteration_and_slot(runs, scene_file, variant, rule):
    trace, bug = runs[variant]
    assert bug is not None, f"the {variant} bug never fired on this scene: pick another"
    done = ploc_verify(trace, scene_file, "--json")
    assert done.returncode == 1, done.stdout + done.stderr
    v = json.loads(done.stdout)["violation"]
    assert (v["rule"], v["level"], v["iteration"], v["slot"]) == (rule, 3, *bug)
    assert v["step"] == {"merge.mutual": "mutual_merges", "nn.minimum": "nearest_neighbours"}[rule]
    text = ploc_verify(trace, scene_file).stdout
    assert text.startswith(f"{trace}: rule {rule} broken (level 3) at iteration {bug[0]}, step ") and f"slot {bug[1]}" in text


def test_verify_without_the_scene_checks_against_the_traces_own_leaves(runs):
    report = verify(read_trace_data(runs["window"][0]))
    assert report.violation is not None and report.violation.rule_id == "nn.minimum"
    assert any("own leaves" in note for note in report.notes)


def test_the_header_writes_what_the_strict_readers_read_back_identical(tmp_path):
    original = build(load_scene("builtin:teaching"), Config(leaves="adaptive", radius=3), impl="vectorized", record=True).trace
    folder = tmp_path / "arrays"
    folder.mkdir()
    for name, a in original.arrays.items():
        np.save(folder / (name.replace("/", "__") + ".npy"), a)
    for key in ("execution", "created_by", "digest"):
        (folder / f"meta_{key}.txt").write_text(original.meta[key])
    (folder / "meta_config.json").write_text(json.dumps(original.meta["config"]))
    out = tmp_path / "copy.trace"
    done = subprocess.run([str(compiled("copy_trace.cpp", "copy_trace", [])), str(folder), str(out)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert "C ABI refused: ploc_trace: sort/wrong is not an array of the trace format" in done.stderr
    assert "C ABI refused: ploc_trace: nodes/left has shape (2), the format needs (M) with N = 2" in done.stderr
    copy = load_trace(out)
    assert compare_traces(original, copy) is None and copy.meta["digest"] == original.meta["digest"]
    assert sorted(copy.arrays) == sorted(original.arrays)
    assert not list(tmp_path.glob("*.tmp"))
    partial = read_trace_data(f"{out}.c.trace")  # two primitives, sort/order and one iteration's nn
    assert sorted(partial.arrays) == ["iterations/nn", "iterations/offsets", "sort/order"]


def test_the_debuggers_reader_opens_the_headers_traces(runs, tmp_path):
    from ploc.reference.cli.debug import debugger_binary
    from ploc.reference.spec.errors import PlocError

    try:
        binary = debugger_binary(build=False)
    except PlocError as e:
        pytest.fail(f"{e}: `make test` builds it (viz/egui/build.mk)")
    for trace in (runs["plain"][0], runs["window"][0]):
        done = subprocess.run([str(binary), str(trace), "--check"], capture_output=True, text=True, timeout=60)
        assert done.returncode == 0, done.stderr
        assert "ploc_plain.cpp trace" in done.stdout and "absent: frame/exponent, morton/frame_lo" in done.stdout


def test_the_debugger_opens_at_verifys_first_violation(runs, scene_file, tmp_path):
    trace, (k, slot) = runs["window"]
    report = tmp_path / "violation.json"
    report.write_text(ploc_verify(trace, scene_file, "--json").stdout)
    node = json.loads(report.read_text())["violation"]["node"]
    done = subprocess.run([str(ROOT / ".venv" / "bin" / "ploc"), "debug", str(trace), "--violation", str(report), "--check",
                           "--no-build"], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert f"violation nn.minimum: opens at iteration {k} · nearest_neighbours, node {node} selected, breakpoint set" in done.stdout


def test_ploc_view_draws_a_foreign_trace_at_its_violation(runs, tmp_path):
    trace, (k, slot) = runs["window"]
    png = tmp_path / "window.png"
    done = subprocess.run([str(ROOT / ".venv" / "bin" / "ploc"), "view", str(trace), "--step", f"nearest_neighbours:{k}",
                           "--cluster", str(slot), "--views", "window,candidates", "--save", str(png)],
                          capture_output=True, text=True, timeout=300, env={**__import__("os").environ, "MPLBACKEND": "Agg"})
    assert done.returncode == 0, done.stderr
    assert "absent from the trace, shown as placeholders or derived from nn: frame/exponent" in done.stderr
    assert png.stat().st_size > 10_000 and f"iteration {k} (of" in done.stdout


def test_a_trace_of_nn_and_nodes_only_opens_in_the_visualizers(runs, tmp_path):
    from ploc.reference.io.archive import read_archive, write_archive
    from ploc.reference.io.foreign import absent, load_any_trace

    meta, arrays = read_archive(runs["plain"][0], "ploc-trace", 1)
    keep = ("sort/order", "nodes/lo", "nodes/hi", "nodes/left", "nodes/right", "iterations/offsets", "iterations/nn")
    write_archive(tmp_path / "nn-only.trace", {"format": "ploc-trace", "version": 1, "primitives": meta["primitives"]},
                  {k: arrays[k] for k in keep})
    t = load_any_trace(tmp_path / "nn-only.trace")
    for name in ("iterations/clusters", "iterations/new_node", "iterations/next_position"):
        assert np.array_equal(t.arrays[name], arrays[name]), name  # rebuilt from nn exactly as recorded
    assert {"iterations/distance", "bvh/lo", "meta.json config"} <= set(absent(t))


def test_the_debug_your_own_ploc_page_shows_real_output(runs, scene_file):
    """Each `ploc ...` command in docs/debug-your-own-ploc.md's console blocks, run on the same
    traces (the same boxes, radius 8), prints what the page shows (timings masked)."""
    import os

    folder = scene_file.parent
    env = {**os.environ, "PATH": f"{ROOT / '.venv' / 'bin'}{os.pathsep}{os.environ['PATH']}", "MPLBACKEND": "Agg"}
    subprocess.run(["ploc", "trace", "builtin:teaching", "--leaves", "adaptive", "-o", "teaching.trace", "--json"], cwd=folder,
                   env=env, capture_output=True, check=True)
    page = (ROOT / "docs" / "debug-your-own-ploc.md").read_text()
    mask = lambda text: re.sub(r"opened in [0-9.]+ s", "opened in T s", text).strip()  # noqa: E731
    checked = 0
    for block in re.findall(r"```console\n(.*?)```", page, re.S):
        for command, shown in re.findall(r"^\$ (.*)\n((?:(?!\$ ).*\n)*)", block, re.M):
            if not command.startswith("ploc "):
                continue
            if command.startswith("ploc debug"):
                command += " --no-build"
            done = subprocess.run(command, shell=True, cwd=folder, env=env, capture_output=True, text=True, timeout=300)
            out = done.stdout + done.stderr if command.startswith("ploc view") else done.stdout
            got = "\n".join(sorted(mask(out).splitlines())) if command.startswith("ploc view") else mask(out)
            want = "\n".join(sorted(mask(shown).splitlines())) if command.startswith("ploc view") else mask(shown)
            assert got == want, f"$ {command}\n--- the page shows:\n{want}\n--- the run prints:\n{got}"
            checked += 1
    assert checked >= 6


def test_the_rust_writers_trace_reads_back_and_verifies(tmp_path):
    """viz/egui/examples/write_trace.rs (built with the debugger's tests) writes a four-box run."""
    from ploc.reference.cli.debug import debugger_binary
    from ploc.reference.spec.errors import PlocError

    try:
        example = debugger_binary(build=False).parent / "examples" / "write_trace"
    except PlocError as e:
        pytest.fail(f"{e}: `make test` builds it (viz/egui/build.mk)")
    if not example.exists():
        pytest.fail(f"{example} is missing: `make egui-test` builds the examples (cargo build --all-targets)")
    out = tmp_path / "rust.trace"
    subprocess.run([str(example), str(out)], check=True, timeout=60)
    t = read_trace_data(out)
    assert t.execution == "write_trace.rs" and t.iterations == 2 and t["iterations/nn"].tolist() == [1, 0, 3, 2, 1, 0]
    report = verify(t)
    assert report.violation is None and report.claimed == 3 and report.levels[3].status == "partial"  # no Morton codes


def test_a_c_program_writes_a_trace_through_the_c_abi(tmp_path):
    """tests/foreign/c_user.c, compiled as C99 with ploc_trace_c.h, linked with the C ABI's C++ unit."""
    gcc = shutil.which("gcc")
    if gcc is None:
        pytest.fail("gcc is needed (.ci/apt-packages.txt installs g++, which brings it)")
    api = compiled("c_api.cpp", "c_api.o", ["-c"])
    user = tmp_path / "c_user.o"
    done = subprocess.run([gcc, "-std=c99", "-Wall", "-Wextra", "-Werror", f"-I{HEADER.parent}", "-c", str(SOURCES / "c_user.c"),
                           "-o", str(user)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    program = tmp_path / "c_user"
    subprocess.run([shutil.which("g++"), str(user), str(api), "-o", str(program)], check=True)
    subprocess.run([str(program), str(tmp_path / "c.trace")], check=True, timeout=30)
    t = read_trace_data(tmp_path / "c.trace")
    assert t.execution == "c_user.c" and sorted(t.arrays) == ["iterations/nn", "iterations/offsets", "sort/order"]


def test_the_python_writers_trace_is_read_by_the_debugger(tmp_path):
    from ploc.reference.cli.debug import debugger_binary
    from ploc.reference.io.trace_writer import TraceWriter
    from ploc.reference.spec.errors import PlocError

    try:
        binary = debugger_binary(build=False)
    except PlocError as e:
        pytest.fail(f"{e}: `make test` builds it (viz/egui/build.mk)")
    original = build(load_scene("builtin:teaching"), Config(leaves="adaptive"), impl="vectorized", record=True).trace
    save_trace(original, tmp_path / "a.trace")
    with TraceWriter(tmp_path / "b.trace", original.primitives, execution="TraceWriter", config=original.meta["config"]) as w:
        w.meta["digest"] = original.meta["digest"]
        for name, a in original.arrays.items():
            if not name.startswith("iterations/"):
                w.array(name, a)
        for k in range(original.iterations):
            w.iteration(**original.iteration(k))
    done = subprocess.run([str(binary), str(tmp_path / "a.trace"), str(tmp_path / "b.trace"), "--first-divergence"],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0 and "identical" in done.stdout, done.stdout + done.stderr
