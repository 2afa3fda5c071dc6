"""The egui debugger from the Python side: `ploc debug`, the Rust first divergence against
reference/spec/compare.py, the error paths, and the real window under Xvfb.

`make test` builds viz/egui (viz/egui/build.mk, in its light `egui-test` profile) and runs its Rust
tests before this suite, and names that binary in $PLOC_DEBUGGER; these tests never start a cargo
build of their own (a fake cargo checks the build-on-first-use logic instead).
"""

from __future__ import annotations

import json
import os
import select
import shutil
import subprocess
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest

from ploc.reference.cli import debug
from ploc.reference.cli.main import main
from ploc.reference.spec.compare import compare_traces
from ploc.reference.spec.errors import PlocError
from ploc.reference.spec.trace import Trace
from ploc.reference.io import load_trace, save_trace

from conftest import scene

ROOT = Path(__file__).resolve().parents[1]
FIXTURES = ROOT / "build" / "egui-fixtures"


@pytest.fixture(scope="module")
def binary() -> Path:
    """The debugger `make test` built ($PLOC_DEBUGGER, which conftest.py also sets when pytest runs on
    its own after a `make test`), else the release build; a clear failure if neither is there."""
    try:
        return debug.debugger_binary(build=False)
    except PlocError as e:
        pytest.fail(f"{e}: `make test` builds it (viz/egui/build.mk: make egui-test)")


@pytest.fixture(scope="module")
def teaching(tmp_path_factory) -> Path:
    from ploc.reference import Config
    from ploc.reference import build

    path = tmp_path_factory.mktemp("egui") / "teaching.trace"
    save_trace(build(scene("builtin:teaching"), Config(leaves="adaptive"), impl="vectorized", record=True).trace, path)
    return path


def run_binary(binary: Path, *args, env=None) -> subprocess.CompletedProcess:
    return subprocess.run([str(binary), *map(str, args)], capture_output=True, text=True, timeout=60, env=env)


def test_fixture_traces_are_what_the_reference_writes_now(teaching):
    """The Rust tests read build/egui-fixtures/, which make rewrites when reference/ changes:
    they must hold exactly what the current reference writes."""
    fixture = FIXTURES / "teaching.trace"
    if not fixture.is_file():
        pytest.fail(f"{fixture} is missing: `make test` writes it (make egui-fixtures)")
    assert compare_traces(load_trace(fixture), load_trace(teaching)) is None


def test_ploc_debug_check_opens_the_trace(binary, teaching, capfd):
    assert main(["debug", str(teaching), "--check", "--no-build"]) == 0
    out = capfd.readouterr().out
    assert "40 primitives" in out and "(with collapse)" in out


def test_ploc_debug_diffs_two_traces(binary, teaching, tmp_path, capfd):
    other = tmp_path / "r2.trace"
    from ploc.reference import Config
    from ploc.reference import build

    save_trace(build(scene("builtin:teaching"), Config(leaves="adaptive", radius=2), impl="vectorized", record=True).trace, other)
    assert main(["debug", str(teaching), str(other), "--check", "--no-build"]) == 1
    assert "first divergence at step input: config is" in capfd.readouterr().out


def _tampered(trace: Trace, edit) -> Trace:
    arrays = {k: v.copy() for k, v in trace.arrays.items()}
    edit(arrays)
    return Trace(dict(trace.meta), arrays)


def _first_new_node(arrays, k):
    off = arrays["iterations/offsets"]
    new = arrays["iterations/new_node"][off[k]:off[k + 1]]
    return int(new[new >= 0][0])


def _slot(arrays, k, i):
    return int(arrays["iterations/offsets"][k]) + i


def _swap_children(a, node):
    """Swap a node's children: still a valid tree, another run."""
    left, right = a["nodes/left"], a["nodes/right"]
    left[node], right[node] = int(right[node]), int(left[node])


def _flip_ulp(a, i):
    a.view(np.uint32)[i] += 1


CASES = {
    "identical": lambda a: None,
    "morton code": lambda a: a["morton/codes"].__setitem__(7, a["morton/codes"][7] ^ np.uint64(1)),
    "sort": lambda a: a["sort/order"].__setitem__(slice(3, 5), a["sort/order"][4:2:-1].copy()),
    "leaf box": lambda a: a["nodes/lo"].__setitem__((-3, 1), a["nodes/lo"][-3, 1] - 1),
    "clusters": lambda a: a["iterations/clusters"].__setitem__(slice(_slot(a, 2, 1), _slot(a, 2, 3)),
                                                               a["iterations/clusters"][_slot(a, 2, 2):_slot(a, 2, 0):-1].copy()),
    "nn": lambda a: a["iterations/nn"].__setitem__(_slot(a, 3, 4), 0),
    "distance": lambda a: _flip_ulp(a["iterations/distance"], _slot(a, 1, 6)),
    "new node box": lambda a: a["nodes/hi"].__setitem__((_first_new_node(a, 2), 0), a["nodes/hi"][_first_new_node(a, 2), 0] + 1),
    "new node child": lambda a: _swap_children(a, _first_new_node(a, 1)),
    "compaction": lambda a: a["iterations/next_position"].__setitem__(_slot(a, 4, 1), -1),
    "collapse cost": lambda a: a["collapse/cost"].__setitem__(9, a["collapse/cost"][9] * 2),
    "collapse infinity": lambda a: a["collapse/cost_interior"].__setitem__(3, np.float32(np.inf)),
    "bvh prims": lambda a: a["bvh/prims"].__setitem__(slice(0, 2), a["bvh/prims"][1::-1].copy()),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_first_divergence_matches_compare_py(binary, teaching, tmp_path, case):
    """`ploc-debugger --first-divergence --json` finds what compare.py finds, field for field,
    and prints the same message."""
    a = load_trace(teaching)
    b = _tampered(a, CASES[case])
    path_b = tmp_path / "b.trace"
    save_trace(b, path_b)
    expected = compare_traces(a, load_trace(path_b))
    done = run_binary(binary, teaching, path_b, "--first-divergence", "--json")
    assert done.returncode == (0 if expected is None else 1), done.stderr
    got = json.loads(done.stdout)
    if expected is None:
        assert got == {"identical": True, "divergence": None}
        return
    d = got["divergence"]
    assert case == "identical" or not got["identical"]
    want = json.loads(json.dumps({**expected.__dict__, "message": str(expected)}))
    assert d == want


def _rewrite_meta(src: Path, dst: Path, **changes) -> None:
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "meta.json":
                meta = json.loads(data)
                meta.update(changes)
                data = json.dumps(meta).encode()
            zout.writestr(item.filename, data)


def test_error_paths_name_the_file_and_the_problem(binary, teaching, tmp_path, capsys):
    newer = tmp_path / "newer.trace"
    _rewrite_meta(teaching, newer, version=2)
    truncated = tmp_path / "truncated.trace"
    truncated.write_bytes(teaching.read_bytes()[: teaching.stat().st_size // 2])
    corrupt = tmp_path / "corrupt.trace"
    corrupt.write_bytes(b"PK\x03\x04 not really a zip")
    for path, message in ((newer, "ploc-trace version 2 is newer than this debugger reads (up to 1); upgrade ploc-lab"),
                          (truncated, "truncated or corrupt ploc-trace file"),
                          (corrupt, "truncated or corrupt ploc-trace file")):
        done = run_binary(binary, path, "--check")
        assert done.returncode == 2
        assert f"ploc-debugger: error: {path}: " in done.stderr and message in done.stderr, done.stderr
        assert "panicked" not in done.stderr
    # `ploc debug` refuses a missing file itself, before starting anything.
    assert main(["debug", str(tmp_path / "absent.trace"), "--check"]) == 2
    assert "absent.trace: file not found" in capsys.readouterr().err
    done = run_binary(binary, tmp_path / "absent.trace", "--check")
    assert done.returncode == 2 and "absent.trace: file not found" in done.stderr
    done = run_binary(binary, "--bogus")
    assert done.returncode == 2 and "unknown option --bogus" in done.stderr


def test_ploc_debug_needs_a_display_for_the_window(teaching, monkeypatch, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["debug", str(teaching)]) == 2
    assert "no display" in capsys.readouterr().err


def _fake_crate(tmp_path: Path) -> tuple[Path, Path, Path]:
    """A crate and a fake cargo that logs its arguments and, for `build`, writes the lean binary."""
    crate = tmp_path / "crate"
    (crate / "src").mkdir(parents=True)
    (crate / "Cargo.toml").write_text("[package]\n")
    (crate / "src" / "main.rs").write_text("fn main() {}\n")
    tools = tmp_path / "bin"
    tools.mkdir()
    log = tmp_path / "cargo.log"
    cargo = tools / "cargo"
    cargo.write_text(f'#!/bin/sh\n[ "$1" = build ] || exit 1\necho "$@" >> {log}\nmkdir -p target/egui-test\n'
                     'echo \'{"reason":"compiler-artifact","target":{"name":"ploc-debugger","kind":["bin"]}}\'\n'
                     'printf "#!/bin/sh\\necho debugger \\"$@\\"\\n" > target/egui-test/ploc-debugger\n'
                     "chmod +x target/egui-test/ploc-debugger\n")
    cargo.chmod(0o755)
    return crate, tools, log


def _fake_binary(path: Path, mtime: float) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("#!/bin/sh\necho debugger \"$@\"\n")
    path.chmod(0o755)
    os.utime(path, (mtime, mtime))
    return path


def test_ploc_debug_builds_the_lean_debugger_on_first_use(tmp_path, monkeypatch, capfd):
    crate, tools, log = _fake_crate(tmp_path)
    target = crate / "target"
    monkeypatch.delenv("PLOC_DEBUGGER", raising=False)
    monkeypatch.delenv("CARGO_TARGET_DIR", raising=False)
    monkeypatch.setenv("PATH", f"{tools}:/usr/bin:/bin")
    with pytest.raises(PlocError, match="not built .* `ploc debug` without --no-build"):
        debug.debugger_binary(build=False, crate=crate)
    assert debug.debugger_binary(crate=crate) == target / "egui-test" / "ploc-debugger"
    assert log.read_text().split("\n")[0] == \
        "build --profile egui-test --locked --bin ploc-debugger --message-format json-render-diagnostics"
    err = capfd.readouterr().err
    assert "building the debugger (lean profile, once)" in err and "1/" in err, err  # the progress bar counts crates
    # Up to date: no second build.
    debug.debugger_binary(crate=crate)
    assert len(log.read_text().splitlines()) == 1
    # A source newer than the binary: built again.
    later = time.time() + 5
    os.utime(crate / "src" / "main.rs", (later, later))
    debug.debugger_binary(crate=crate)
    assert len(log.read_text().splitlines()) == 2


def test_ploc_debug_runs_the_freshest_build_there_is(tmp_path, monkeypatch, capfd):
    """The optimised build when it is up to date, else the lean one `make test` and `make demo` build;
    --no-build runs even a stale one (with a note) rather than failing; $CARGO_TARGET_DIR is honoured."""
    crate, _, _ = _fake_crate(tmp_path)
    target = tmp_path / "elsewhere"
    monkeypatch.delenv("PLOC_DEBUGGER", raising=False)
    monkeypatch.setenv("CARGO_TARGET_DIR", str(target))
    monkeypatch.setenv("PATH", str(tmp_path / "empty"))  # no cargo: nothing may be built here
    now = time.time()
    os.utime(crate / "src" / "main.rs", (now, now))
    lean = _fake_binary(target / "egui-test" / "ploc-debugger", now + 1)
    release = _fake_binary(target / "release" / "ploc-debugger", now - 100)  # older than the sources
    assert debug.debugger_binary(build=False, crate=crate) == lean
    os.utime(release, (now + 2, now + 2))
    assert debug.debugger_binary(build=False, crate=crate) == release
    os.utime(release, (now - 100, now - 100))
    os.utime(lean, (now - 100, now - 100))
    assert debug.debugger_binary(build=False, crate=crate) == release
    assert "older than the sources" in capfd.readouterr().err


def test_ploc_debug_cluster_selects_the_node_in_that_slot(teaching, tmp_path, monkeypatch, capfd):
    """`--cluster S` is slot S (what compare's "cluster S" means); `--node`/`--select` is a node id."""
    fake = _fake_binary(tmp_path / "ploc-debugger", time.time())
    monkeypatch.setenv("PLOC_DEBUGGER", str(fake))
    held = int(load_trace(teaching).iteration(1)["clusters"][3])
    assert main(["debug", str(teaching), "--check", "--step", "mutual_merges:1", "--cluster", "3"]) == 0
    out, err = capfd.readouterr()
    assert f"--step mutual_merges:1 --select {held} --check" in out, out
    assert f"cluster 3 (slot 3 of iteration 1) is node {held}" in err
    assert main(["debug", str(teaching), "--check", "--node", "71"]) == 0
    assert "--select 71 --check" in capfd.readouterr().out
    assert main(["debug", str(teaching), "--check", "--step", "sort", "--cluster", "99"]) == 2
    assert "--cluster 99: iteration 0 of" in capfd.readouterr().err


def test_ploc_debug_without_cargo_says_what_to_install(tmp_path, monkeypatch):
    crate, _, _ = _fake_crate(tmp_path)
    monkeypatch.delenv("PLOC_DEBUGGER", raising=False)
    monkeypatch.delenv("CARGO_TARGET_DIR", raising=False)
    monkeypatch.setenv("PATH", str(tmp_path / "empty"))
    with pytest.raises(PlocError, match=r"cargo is not installed: install Rust >= 1\.95"):
        debug.debugger_binary(crate=crate)
    monkeypatch.setenv("PLOC_DEBUGGER", str(tmp_path / "nowhere"))
    with pytest.raises(PlocError, match="not an executable file"):
        debug.debugger_binary()


@pytest.fixture(scope="module")
def xvfb():
    """A private X server (Debian xvfb, in .ci/apt-packages.txt) on a display it picks itself."""
    if shutil.which("Xvfb") is None:
        pytest.fail("Xvfb is not installed (Debian package xvfb, in .ci/apt-packages.txt)")
    read, write = os.pipe()
    server = subprocess.Popen(["Xvfb", "-displayfd", str(write), "-screen", "0", "1280x800x24", "-nolisten", "tcp"],
                              pass_fds=(write,), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(write)
    answer = b""
    while not answer.endswith(b"\n"):  # the server writes its display number, then a newline, once ready
        ready, _, _ = select.select([read], [], [], 20)
        chunk = os.read(read, 16) if ready else b""
        if not chunk:
            break
        answer += chunk
    number = answer.decode().strip()
    os.close(read)
    if not number:
        server.kill()
        pytest.fail("Xvfb did not start")
    yield f":{number}"
    server.terminate()
    server.wait(timeout=10)


def test_the_window_steps_through_every_step_under_xvfb(binary, teaching, xvfb):
    """The real eframe window (glow on Mesa's llvmpipe): --bench steps through every step, one per
    frame, and exits with its timings."""
    env = dict(os.environ, DISPLAY=xvfb, LIBGL_ALWAYS_SOFTWARE="1")
    done = run_binary(binary, teaching, "--bench", "--select", "60", "--size", "1000x700", env=env)
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout.strip().splitlines()[-1])
    assert report["steps"] == 30 and report["frames"] >= 29, report
    assert report["frame_wall_ms"]["median"] > 0


def _read_ppm(path: Path) -> np.ndarray:
    """A binary PPM (P6, 8 bits) as an (H, W, 3) uint8 array."""
    data = path.read_bytes()
    magic, width, height, depth = data.split(maxsplit=4)[:4]
    assert magic == b"P6" and depth == b"255", data[:20]
    w, h = int(width), int(height)
    return np.frombuffer(data[-w * h * 3:], dtype=np.uint8).reshape(h, w, 3)


def _near(image: np.ndarray, rgb, tolerance=12) -> int:
    """How many pixels are within `tolerance` of the colour `rgb` in every channel."""
    return int((np.abs(image.astype(np.int16) - np.array(rgb, dtype=np.int16)) <= tolerance).all(axis=2).sum())


# The palette of viz/egui/src/views/colors.rs: what a frame of the mutual merges must show.
SELECTED, NEW_NODE, MUTUAL, ACCENT = (220, 30, 120), (40, 160, 80), (235, 140, 20), (20, 80, 160)


def test_ploc_debug_opens_the_window(binary, teaching, xvfb, tmp_path):
    """`ploc debug` opens the real window (glow on Mesa's llvmpipe under Xvfb) at the mutual merges of
    iteration 1 with node 45 selected; the frame it rendered, read back from the GPU
    ($PLOC_DEBUGGER_SCREENSHOT), shows them: the step's name in the accent colour, the merges' new
    nodes in green in the strip and the scene, the mutual pairs in orange, the selection in magenta,
    on the light theme's background."""
    shot = tmp_path / "window.ppm"
    env = dict(os.environ, DISPLAY=xvfb, LIBGL_ALWAYS_SOFTWARE="1", PLOC_DEBUGGER=str(binary),
               PLOC_DEBUGGER_SCREENSHOT=str(shot))
    done = subprocess.run([str(ROOT / ".venv" / "bin" / "ploc"), "debug", str(teaching), "--no-build",
                           "--step", "mutual_merges:1", "--select", "45"],
                          env=env, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    image = _read_ppm(shot)
    h, w, _ = image.shape
    assert w >= 800 and h >= 600, image.shape
    light = int((image.min(axis=2) >= 235).sum())
    assert light > 0.3 * w * h, f"only {light} of {w * h} pixels are background"
    assert len(np.unique(image.reshape(-1, 3), axis=0)) > 200, "a frame of flat colour"
    counts = {name: _near(image, rgb) for name, rgb in
              (("selection", SELECTED), ("new nodes", NEW_NODE), ("mutual pairs", MUTUAL), ("step name", ACCENT))}
    assert counts["new nodes"] > 500 and counts["mutual pairs"] > 50, counts
    assert counts["selection"] > 100 and counts["step name"] > 30, counts
    # The toolbar row with the step's name lies in the top tenth of the window.
    top = image[: h // 10]
    assert _near(top, ACCENT) > 30, "the step name is not in the toolbar"


def test_make_demo_starts_the_lean_debugger_build_in_the_background():
    """`make demo` (a dry run here) starts the build `ploc debug` runs, detached and niced, so the
    debugger opens at once afterwards."""
    done = subprocess.run(["make", "-n", "demo"], cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    line = next((x for x in done.stdout.splitlines() if "--bin ploc-debugger" in x), "")
    assert "nohup nice" in line and f"--profile {debug.LEAN} --locked --bin {debug.NAME}" in line, done.stdout
    assert "< /dev/null &" in done.stdout
