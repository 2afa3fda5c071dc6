#!/usr/bin/env bash
# The CUDA backend's first run on a GPU machine: one command, about 5 minutes, so that a second
# run fits in 15 minutes of device time (docs/benchmarks-native.md, "Ready to run on a GPU").
#
#   here:          bash gpu/cuda/device_prepare.sh   (stages the scenes in build/device: carry it)
#   GPU machine:   bash gpu/cuda/device_check.sh     (results in $OUT, else build/device-results)
#   no GPU (here): bash gpu/cuda/device_check.sh     (the dry run: every step a CPU can do)
#
# The GPU machine is bare and offline: its own python3 (numpy, pytest, pytest-xdist, nanobind,
# cmake, ninja), its own CUDA toolkit, compute-sanitizer and ncu; no .venv and no ../shared. So
# everything is built there, for that python, into build/ploc-cuda-device. Steps, in order of
# importance, each under a time limit cut from what is left of PLOC_DEVICE_BUDGET (300 s):
#   0. probe       GPU, nvcc, CCCL, compute-sanitizer, ncu, python3, Python.h, nanobind, pytest
#   1. build       CMake + Ninja, sm_90 only (PLOC_CUDA_ARCHS=90) and native; the Python modules
#                  only where Python's headers and nanobind are (the C++ steps need neither)
#   2. smoke       ploc_example_cuda --digests in its own process under CUDA_LAUNCH_BLOCKING=1 and
#                  PLOC_CUDA_SYNC_CHECK=1 (a fault is reported by the pass that made it, and
#                  poisons no other step), against ploc_example (native, on the CPU, alongside):
#                  the built-in scenes, teapot, bunny and dragon_res2, r in {1, 14, 300, 800},
#                  both tie rules, binary and adaptive; the first differing line is named
#   3. sanitizers  compute-sanitizer memcheck, racecheck, initcheck and synccheck on teapot,
#                  r = 14 and r = 300, adaptive (every kernel of the build and of the collapse)
#   4. traces      gpu/cuda/device_traces.py: CUDA against native, whole traces, on the block and
#                  tile edges, duplicate-heavy scenes, 63-bit codes and every Config option
#   5. CUDA tests  tests/test_cuda.py only (the CPU tests ran where they always run)
#   6. benchmark   gpu/cuda/bench/gpu_bench.py at 1M and 10M: per-step times, GB/s, device bytes
#                  per primitive, the tree checked against native at 1M
#   7. ncu         one Nsight Compute SpeedOfLight section per main kernel (skipped without ncu),
#                  stopping where only the gl step's share is left (PLOC_DEVICE_GL_RESERVE, 45 s)
#   8. gl          the GL build's device check, --quick (reference/cli/programs/gl_device_check.py:
#                  teapot and bunny, gl against vectorized and CUDA on the same card, digests
#                  compared; bunny's per-stage table) in what is left of the budget; skipped by
#                  name where moderngl, glcontext or libEGL cannot be had offline (gpu/gl/device_env.sh
#                  takes them from build/device) or no NVIDIA EGL vendor file is found
# Without a GPU the script says so and runs what a CPU can: the probe, the build (the CUDA library,
# example and module compiled for sm_90 too where nvcc is found, not run), the native side of the
# smoke run, the traces native against vectorized, the CUDA tests (which then skip but the module
# probe), the benchmark on the native backend at 1M, the gl step on Mesa's llvmpipe (--dry-run:
# digests checked, times not a GPU's); the rest is skipped by name. PLOC_DEVICE_DRY_CUDA=0 leaves
# the CUDA compile out of a dry run.
# PLOC_DEVICE_STEPS="smoke,bench,ncu" (any of smoke sanitizers traces tests bench ncu gl) runs only
# those after the build, e.g. for a second run on a warm machine, whose build is incremental.
# Results, the eight files the device tool brings back (it brings no more): summary.txt (the probe,
# every step's outcome, the benchmark's and the gl check's lines), build.log, smoke.txt,
# sanitizers.txt, trace_check.txt, tests.log, bench.json (the benchmark's report, and the gl
# check's under "gl"), ncu.txt.
set -uo pipefail
cd "$(dirname "$0")/../.."
RESULTS=${1:-${OUT:-build/device-results}}
mkdir -p "$RESULTS"
RESULTS=$(cd "$RESULTS" && pwd)
WORK=$(mktemp -d /tmp/ploc-device.XXXXXX)
START=$(date +%s)
BUDGET=${PLOC_DEVICE_BUDGET:-300}
GL_RESERVE=${PLOC_DEVICE_GL_RESERVE:-45}
STEPS=",${PLOC_DEVICE_STEPS:-smoke,sanitizers,traces,tests,bench,ncu,gl},"
want() { case "$STEPS" in *",$1,"*) return 0 ;; *) note "$1: not asked for (PLOC_DEVICE_STEPS)"; return 1 ;; esac; }
elapsed() { echo $(( $(date +%s) - START )); }
left() { echo $(( BUDGET - $(elapsed) )); }
limit() { local l; l=$(left); echo $(( $1 < l ? $1 : l )); }  # limit MAX: MAX or what is left
note() { echo "[$(elapsed) s] $*" | tee -a "$RESULTS/summary.txt"; }
run_step() {  # run_step NAME LIMIT LOG COMMAND...: run under a time limit, record the outcome
  local name=$1 max=$2 log=$3; shift 3
  if [ "$max" -le 5 ]; then note "$name: SKIPPED (no time left in the ${BUDGET} s budget)"; return 1; fi
  local t0 rc word
  t0=$(date +%s)
  timeout --kill-after=5 "$max" "$@" >> "$log" 2>&1
  rc=$?
  word=PASSED; [ $rc -ne 0 ] && word="FAILED (exit $rc)"; [ $rc -eq 124 ] && word="TIMED OUT after $max s"
  note "$name: $word in $(( $(date +%s) - t0 )) s (log: $(basename "$log"))"
  tail -n 3 "$log" | sed 's/^/    /' | tee -a "$RESULTS/summary.txt"
  return $rc
}
: > "$RESULTS/summary.txt"
note "device check of $(git rev-parse --short HEAD 2>/dev/null || echo 'this tree') on $(hostname), $(date -u +%Y-%m-%dT%H:%MZ)"

# 0. Probe: what this machine has.
GPU=0
if command -v nvidia-smi >/dev/null && nvidia-smi -L 2>/dev/null | grep -q '^GPU'; then GPU=1; fi
if [ -z "${PLOC_DEVICE_PYTHON:-}" ] && [ $GPU = 0 ] && [ -x .venv/bin/python ]; then PLOC_DEVICE_PYTHON=.venv/bin/python; fi
PY=${PLOC_DEVICE_PYTHON:-python3}
site=$("$PY" -c "import sysconfig; print(sysconfig.get_paths()['purelib'])" 2>/dev/null)
NVCC=${NVCC:-$(command -v nvcc || { [ -x /usr/local/cuda/bin/nvcc ] && echo /usr/local/cuda/bin/nvcc; } || { [ -x "$site/nvidia/cu13/bin/nvcc" ] && echo "$site/nvidia/cu13/bin/nvcc"; } || echo "")}
CUDA_ROOT=$([ -n "$NVCC" ] && cd "$(dirname "$NVCC")/.." && pwd)
CCCL=""
for c in "$CUDA_ROOT/include/cccl" "$CUDA_ROOT/targets/x86_64-linux/include/cccl" "$CUDA_ROOT/include" \
         "$CUDA_ROOT/targets/x86_64-linux/include" "$site/nvidia/cu13/include/cccl"; do
  if [ -f "$c/thrust/version.h" ]; then CCCL=$c; break; fi
done
PY_INCLUDE=$("$PY" -c "import os, sysconfig; p = sysconfig.get_paths()['include']; print(p if os.path.exists(os.path.join(p, 'Python.h')) else '')" 2>/dev/null)
have() { "$PY" -c "import $1" >/dev/null 2>&1 && echo yes || echo no; }
SANITIZER=$(command -v compute-sanitizer || { [ -n "$CUDA_ROOT" ] && [ -x "$CUDA_ROOT/bin/compute-sanitizer" ] && echo "$CUDA_ROOT/bin/compute-sanitizer"; } || echo "")
NCU=$(command -v ncu || echo "")
{
  echo "== probe"
  echo "GPU: $([ $GPU = 1 ] && nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader || echo 'none (dry run: the CPU steps only)')"
  echo "nvcc: ${NVCC:-none} $([ -n "$NVCC" ] && "$NVCC" --version | tail -n 2 | head -n 1)"
  echo "CCCL headers: ${CCCL:-none}"
  echo "compute-sanitizer: ${SANITIZER:-none}   ncu: ${NCU:-none}"
  echo "python: $(command -v "$PY") $("$PY" --version 2>&1)   Python.h: ${PY_INCLUDE:-none}"
  echo "numpy $(have numpy), pytest $(have pytest), xdist $(have xdist), nanobind $(have nanobind)"
  echo "cmake: $(cmake --version 2>/dev/null | head -n 1)   ninja: $(ninja --version 2>/dev/null || echo none)   cores: $(nproc)"
} >> "$RESULTS/summary.txt" 2>&1
[ -n "$CCCL" ] || { note "no CCCL headers (thrust/version.h) under ${CUDA_ROOT:-any CUDA root}: nothing can be built"; exit 1; }
[ $GPU = 1 ] && [ -z "$NVCC" ] && { note "a GPU but no nvcc: nothing can be built"; exit 1; }

# The package: `ploc` maps onto the top-level folders (pyproject.toml); without an install, a
# folder of links does the same for this process.
if ! "$PY" -c "import ploc.reference" >/dev/null 2>&1; then
  mkdir -p "$WORK/site/ploc" && : > "$WORK/site/ploc/__init__.py"
  for f in reference gpu viz lessons; do ln -s "$PWD/$f" "$WORK/site/ploc/$f"; done
  export PYTHONPATH="$WORK/site${PYTHONPATH:+:$PYTHONPATH}"
fi
# The staged wheels built for this python (cpXY or pure): the device image's python 3.12 where
# gpu/cuda/device_prepare.sh staged for it, none of them in a dry run on another version.
tag=$("$PY" -c "import sys; print(f'cp{sys.version_info[0]}{sys.version_info[1]}')" 2>/dev/null)
wheels=$(ls build/device/wheels/*.whl 2>/dev/null | grep -E -- "-($tag|py3|py2.py3)-" | tr '\n' ' ')
others=$(ls build/device/wheels/*.whl 2>/dev/null | grep -vE -- "-($tag|py3|py2.py3)-" | xargs -r -n1 basename | tr '\n' ' ')
[ -n "$others" ] && note "wheels staged for another python than $tag, not installed: $others"
if [ -n "$wheels" ]; then
  # shellcheck disable=SC2086  # a list of paths
  "$PY" -m pip install -q --no-index --no-deps --no-compile --target "$WORK/wheels" $wheels \
    >> "$RESULTS/summary.txt" 2>&1 && export PYTHONPATH="$WORK/wheels${PYTHONPATH:+:$PYTHONPATH}" \
    && note "installed the staged wheels: $(echo $wheels | xargs -n1 basename | tr '\n' ' ')"
fi
BUILD=build/ploc-cuda-device
export PLOC_CUDA_MODULES="$PWD/$BUILD/modules" PYTHONUNBUFFERED=1 PYTHONDONTWRITEBYTECODE=1
export PLOC_SHARED_SCENES="$PWD/build/device/scenes"
SCENES=$(ls build/device/builtin/*.npy build/device/scenes/{teapot,bunny,dragon_res2}.npy 2>/dev/null | tr '\n' ' ')
[ -n "$SCENES" ] || note "WARNING: no build/device (run gpu/cuda/device_prepare.sh here and carry build/device): no scenes"
PYTHON_OK=0; [ -n "$PY_INCLUDE" ] && [ "$(have nanobind)" = yes ] && [ "$(have numpy)" = yes ] && PYTHON_OK=1
[ $PYTHON_OK = 1 ] || note "no Python headers, nanobind or numpy for $PY: the C++ steps run, the Python steps are skipped"

# 1. Build: sm_90 only; in the dry run too where nvcc is found (compiled and linked, not run).
cuda_flags=()
CUDA_BUILT=0
if [ -n "$NVCC" ] && { [ $GPU = 1 ] || [ "${PLOC_DEVICE_DRY_CUDA:-1}" = 1 ]; }; then
  CUDA_BUILT=1
  cuda_flags=(-DPLOC_CUDA=ON -DCMAKE_CUDA_COMPILER="$NVCC" -DPLOC_CUDA_ARCHS="${PLOC_CUDA_ARCHS:-90}"
              "-DCMAKE_CUDA_FLAGS=-L$CUDA_ROOT/lib64 -L$CUDA_ROOT/lib -L$CUDA_ROOT/targets/x86_64-linux/lib -I$CUDA_ROOT/include")
fi
configure=(cmake -S gpu/cuda -B "$BUILD" -DCMAKE_BUILD_TYPE=Release -DPLOC_CCCL_INCLUDE="$CCCL"
           -DPython_EXECUTABLE="$(realpath -s "$(command -v "$PY")")" -DPLOC_PYTHON=$([ $PYTHON_OK = 1 ] && echo ON || echo OFF)
           "${cuda_flags[@]}")
command -v ninja >/dev/null && configure+=(-G Ninja)
: > "$RESULTS/build.log"
build_label="CUDA sm_${PLOC_CUDA_ARCHS:-90} + native"
[ $GPU = 0 ] && build_label=$([ $CUDA_BUILT = 1 ] && echo "$build_label; no GPU: compiled, not run" || echo "native only: no GPU, no nvcc")
run_step "build ($build_label)" \
  "$(limit 200)" "$RESULTS/build.log" bash -c "$(printf '%q ' "${configure[@]}") && cmake --build $BUILD --parallel $(nproc)" \
  || { note "build failed: nothing else can run"; exit 1; }
EXAMPLE=$BUILD/modules/ploc_example EXAMPLE_CUDA=$BUILD/modules/ploc_example_cuda
if [ $PYTHON_OK = 1 ]; then
  "$PY" -c "from ploc.gpu.cuda import native; print('cuda probe:', native.cuda_unavailable() or 'usable')" 2>&1 \
    | tee -a "$RESULTS/summary.txt"
fi

# 2. Smoke: CUDA against native digests, each backend in its own process.
smoke_native() { "$EXAMPLE" --digests $SCENES > "$WORK/smoke_native.txt"; }
smoke_cuda() { CUDA_LAUNCH_BLOCKING=1 PLOC_CUDA_SYNC_CHECK=1 "$EXAMPLE_CUDA" --digests $SCENES > "$WORK/smoke_cuda.txt"; }
compare_smoke() {
  local n c
  n=$(wc -l < "$WORK/smoke_native.txt"); c=$(wc -l < "$WORK/smoke_cuda.txt")
  echo "native: $n builds, cuda: $c builds (scene r ties leaves nodes fnv1a)"
  paste -d'|' "$WORK/smoke_native.txt" "$WORK/smoke_cuda.txt" \
    | awk -F'|' '$1 != $2 { print "FIRST DIFFERENCE at build " NR ": native \"" $1 "\", cuda \"" $2 "\""; bad = 1; exit }
                 END { if (!bad) print "all " NR " digests identical" }'
  [ "$n" = "$c" ] && cmp -s "$WORK/smoke_native.txt" "$WORK/smoke_cuda.txt"
}
export -f smoke_native smoke_cuda compare_smoke
export EXAMPLE EXAMPLE_CUDA SCENES WORK
: > "$RESULTS/smoke.txt"
if [ -n "$SCENES" ] && want smoke; then
  smoke_limit=$(limit 100)
  if [ $GPU = 1 ]; then
    timeout "$smoke_limit" bash -c smoke_native & native_pid=$!
    run_step "smoke: ploc_example_cuda --digests (CUDA_LAUNCH_BLOCKING=1, PLOC_CUDA_SYNC_CHECK=1)" "$smoke_limit" \
      "$RESULTS/smoke.txt" bash -c smoke_cuda
    wait "$native_pid"; native_rc=$?
    [ $native_rc -ne 0 ] && note "smoke: the native side FAILED (exit $native_rc)"
    run_step "smoke: CUDA digests equal native's" 10 "$RESULTS/smoke.txt" bash -c compare_smoke
    { echo "== native"; cat "$WORK/smoke_native.txt"; echo "== cuda"; cat "$WORK/smoke_cuda.txt"; } >> "$RESULTS/smoke.txt"
  else
    run_step "smoke: native side only (no GPU)" "$smoke_limit" "$RESULTS/smoke.txt" bash -c smoke_native
    { echo "== native ($(wc -l < "$WORK/smoke_native.txt") builds; no GPU: the cuda side is skipped)"
      cat "$WORK/smoke_native.txt"; } >> "$RESULTS/smoke.txt"
  fi
fi

# 3. compute-sanitizer on teapot, r = 14 and r = 300: the eight runs side by side (each is
# bound by the tool's instrumentation on the CPU more than by the GPU), each under its own limit.
: > "$RESULTS/sanitizers.txt"
if ! want sanitizers; then :
elif [ $GPU = 1 ] && [ -n "$SANITIZER" ] && [ -f build/device/scenes/teapot.npy ]; then
  san_limit=$(limit 60)
  t0=$(date +%s)
  for tool in memcheck racecheck initcheck synccheck; do
    for r in 14 300; do
      ( timeout --kill-after=5 "$san_limit" "$SANITIZER" --tool "$tool" --error-exitcode 99 "$EXAMPLE_CUDA" \
          build/device/scenes/teapot.npy "$r" adaptive robust > "$WORK/san_${tool}_$r.log" 2>&1
        echo $? > "$WORK/san_${tool}_$r.rc" ) &
    done
  done
  wait
  for tool in memcheck racecheck initcheck synccheck; do
    for r in 14 300; do
      rc=$(cat "$WORK/san_${tool}_$r.rc")
      word=PASSED; [ "$rc" != 0 ] && word="FAILED (exit $rc)"; [ "$rc" = 124 ] && word="TIMED OUT after $san_limit s"
      note "compute-sanitizer --tool $tool (teapot r=$r adaptive): $word; $(grep -m 1 'ERROR SUMMARY' "$WORK/san_${tool}_$r.log" || echo 'no summary line')"
      { echo "== $tool, teapot r=$r adaptive: $word"; cat "$WORK/san_${tool}_$r.log"; } >> "$RESULTS/sanitizers.txt"
    done
  done
  note "sanitizers took $(( $(date +%s) - t0 )) s"
else
  note "sanitizers: SKIPPED ($([ $GPU = 1 ] && echo 'compute-sanitizer or teapot not found' || echo 'no GPU'))"
fi

# 4. Traces, 5. the CUDA tests, 6. the benchmark: the Python steps.
: > "$RESULTS/trace_check.txt"; : > "$RESULTS/tests.log"; echo '{}' > "$RESULTS/bench.json"
if [ $PYTHON_OK = 1 ]; then
  # The traces and the tests side by side: both are mostly host work around short GPU builds.
  against=$([ $GPU = 1 ] && echo cuda || echo vectorized)
  want traces && run_step "traces: native against $against$([ $GPU = 0 ] && echo ' (no GPU)')" "$(limit 100)" "$WORK/traces.log" \
    "$PY" gpu/cuda/device_traces.py --against "$against" --out "$RESULTS/trace_check.txt" > "$WORK/traces.note" &
  traces_pid=$!
  pytest_args=(tests/test_cuda.py -q -rs -p no:cacheprovider)
  if [ $GPU = 1 ]; then
    [ "$(have xdist)" = yes ] && pytest_args+=(-n 4)
  elif [ $CUDA_BUILT = 0 ]; then  # no nvcc here: no CUDA module, which that test checks `make test` built
    pytest_args+=(--deselect tests/test_cuda.py::test_cuda_module_is_compiled_and_says_why_it_cannot_run)
  fi
  want tests && run_step "tests/test_cuda.py$([ $GPU = 0 ] && echo ' (no GPU: the gpu-marked tests skip)')" "$(limit 100)" \
    "$RESULTS/tests.log" "$PY" -m pytest "${pytest_args[@]}"
  wait
  cat "$WORK/traces.note"  # run_step wrote its lines to summary.txt already
  grep -m 5 DIFFERENT "$RESULTS/trace_check.txt" | tee -a "$RESULTS/summary.txt"
  if [ $GPU = 1 ]; then bench=(--backend cuda --copies 5 50 --save-scene "$WORK/dragon_x5.npy")
  else bench=(--backend native --copies 5 --repeats 3); fi
  want bench && run_step "benchmark ($([ $GPU = 1 ] && echo 'cuda, 1M and 10M' || echo 'native at 1M: no GPU'))" "$(limit 80)" \
    "$WORK/bench.log" "$PY" gpu/cuda/bench/gpu_bench.py --json "$RESULTS/bench.json" "${bench[@]}"
  [ -f "$WORK/bench.log" ] && sed 's/^/    /' "$WORK/bench.log" >> "$RESULTS/summary.txt"
else
  note "traces, CUDA tests, benchmark: SKIPPED (no Python modules)"
fi

# 7. Nsight Compute: the speed of light of each main kernel, first launch, at 1M, adaptive.
: > "$RESULTS/ncu.txt"
KERNELS="DeviceRadixSortOnesweep window_search_kernel mutual_merges_count_kernel mutual_merges_scan_kernel
         mutual_merges_compaction_kernel InteriorCosts WriteCollapsed"
if ! want ncu; then :
elif [ $GPU = 1 ] && [ -n "$NCU" ] && [ -f "$WORK/dragon_x5.npy" ]; then
  case "$STEPS" in *,gl,*) gl_share=$GL_RESERVE ;; *) gl_share=0 ;; esac
  for k in $KERNELS; do
    ncu_limit=$(limit 25); [ $(( $(left) - gl_share )) -lt "$ncu_limit" ] && ncu_limit=$(( $(left) - gl_share ))
    if [ "$ncu_limit" -le 5 ]; then note "ncu SpeedOfLight: $k: SKIPPED (the rest of the budget is the gl step's)"; continue; fi
    echo "== $k" >> "$RESULTS/ncu.txt"
    run_step "ncu SpeedOfLight: $k" "$ncu_limit" "$RESULTS/ncu.txt" \
      "$NCU" --section SpeedOfLight --kernel-name-base demangled -k "regex:$k" -c 1 \
      "$EXAMPLE_CUDA" "$WORK/dragon_x5.npy" 14 adaptive robust
  done
else
  note "ncu: SKIPPED ($([ $GPU = 0 ] && echo 'no GPU' || { [ -z "$NCU" ] && echo 'ncu not found' || echo 'no 1M scene from the benchmark'; }))"
fi
# 8. GL: the GL build's device check, quick, last and in what is left of the budget.
if want gl; then
  source gpu/gl/device_env.sh
  gl_args=(--quick --out "$WORK/gl")
  [ $GPU = 0 ] && gl_args+=(--dry-run)
  [ "$(have numpy)" = yes ] || GL_SKIP=${GL_SKIP:-"no numpy for $PY"}
  if [ -n "$GL_SKIP" ]; then
    note "gl: SKIPPED ($GL_SKIP)"
  else
    run_step "gl: gpu/gl device check --quick ($([ $GPU = 1 ] && echo "EGL vendor file ${__EGL_VENDOR_LIBRARY_FILENAMES:-none}" || echo "no GPU: Mesa's llvmpipe, --dry-run"))" \
      "$(left)" "$WORK/gl.log" "$PY" -m ploc.reference.cli.programs.gl_device_check "${gl_args[@]}"
    [ -f "$WORK/gl.log" ] && sed 's/^/    /' "$WORK/gl.log" >> "$RESULTS/summary.txt"
    if [ -f "$WORK/gl/gl-device-check.json" ]; then
      "$PY" - "$RESULTS/bench.json" "$WORK/gl/gl-device-check.json" <<'PY' || note "gl: could not add its report to bench.json"
import json, sys
report = json.loads(open(sys.argv[1]).read() or "{}")
report["gl"] = json.loads(open(sys.argv[2]).read())
open(sys.argv[1], "w").write(json.dumps(report, indent=2) + "\n")
PY
    fi
  fi
fi
note "done in $(elapsed) s; results in $RESULTS: $(ls "$RESULTS" | tr '\n' ' ')"
rm -rf "$WORK"
