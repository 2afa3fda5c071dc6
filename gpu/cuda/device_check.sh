#!/usr/bin/env bash
# The CUDA backend's check on a GPU machine (issue 4, item 7): build, test, benchmark, in < 8 min.
#
#   here:        bash gpu/cuda/device_prepare.sh            (stages scenes and wheels in build/device)
#   GPU machine: bash gpu/cuda/device_check.sh [RESULTS_DIR] (default $OUT, else build/device-results)
#
# The GPU machine is bare and offline: its own python3 (3.12 with numpy, pytest, xdist, nanobind,
# cmake, ninja), its own CUDA toolkit (nvcc), no .venv (ours is a 3.11 one and too large to carry).
# So everything is built there: both backends, for that python, into build/ploc-cuda-device.
# Steps, each under its own time limit so the whole stays under 8 minutes, each logged:
#   1. environment   nvidia-smi, nvcc, python                         -> environment.txt
#   2. build         CMake + Ninja, sm_80/sm_90/PTX and native        -> build.log
#   3. GPU tests     tests/test_cuda.py (cuda vs native, fast paths,
#                    OOM path, rays) and tests/test_native.py          -> tests.log
#   4. benchmark     gpu/cuda/bench/gpu_bench.py (1M, 10M, binary and
#                    collapsed; GB/s modelled; peak memory)            -> bench.json, bench.log
#   5. shared tests  equivalence/oracle/termination/properties with the
#                    cuda execution, on what time is left              -> shared_tests.log
# summary.txt says what ran, what passed and how long each step took. The results are 7 files in
# one folder (summary.txt, environment.txt and the five above), so the device tool brings them
# all back. Give the device call a timeout of about 560 s: the steps take at most PLOC_DEVICE_BUDGET
# (460 s) plus 10 s of grace each, and the machine's start comes on top.
set -uo pipefail
cd "$(dirname "$0")/../.."
RESULTS=${1:-${OUT:-build/device-results}}
mkdir -p "$RESULTS"
START=$(date +%s)
BUDGET=${PLOC_DEVICE_BUDGET:-460}   # seconds for steps 1-5; the call's own start comes on top
elapsed() { echo $(( $(date +%s) - START )); }
left() { echo $(( BUDGET - $(elapsed) )); }
note() { echo "[$(elapsed) s] $*" | tee -a "$RESULTS/summary.txt"; }
run_step() {  # run_step NAME LIMIT LOG COMMAND...: run under a time limit, record the outcome
  local name=$1 limit=$2 log=$3; shift 3
  if [ "$limit" -le 10 ]; then note "$name: SKIPPED (no time left)"; return 1; fi
  local t0=$(date +%s)
  timeout --kill-after=10 "$limit" "$@" >> "$RESULTS/$log" 2>&1
  local rc=$?
  local word=PASSED; [ $rc -ne 0 ] && word="FAILED (exit $rc)"; [ $rc -eq 124 ] && word="TIMED OUT after $limit s"
  note "$name: $word in $(( $(date +%s) - t0 )) s (log: $log)"
  tail -n 3 "$RESULTS/$log" | sed 's/^/    /' | tee -a "$RESULTS/summary.txt"
  return $rc
}
: > "$RESULTS/summary.txt"
note "device check of $(git rev-parse --short HEAD 2>/dev/null || echo 'this tree') on $(hostname), $(date -u +%Y-%m-%dT%H:%MZ)"

# 1. Environment: the toolkit and python of this machine.
PY=${PLOC_DEVICE_PYTHON:-python3}
NVCC=${NVCC:-$(command -v nvcc || echo /usr/local/cuda/bin/nvcc)}
CUDA_ROOT=$(cd "$(dirname "$NVCC")/.." && pwd)
CCCL=""
for c in "$CUDA_ROOT/include/cccl" "$CUDA_ROOT/targets/x86_64-linux/include/cccl" "$CUDA_ROOT/include" \
         "$CUDA_ROOT/targets/x86_64-linux/include"; do
  if [ -f "$c/thrust/version.h" ]; then CCCL=$c; break; fi
done
{
  nvidia-smi || echo "nvidia-smi failed"
  echo; "$NVCC" --version || echo "no nvcc at $NVCC"
  echo; echo "CUDA root: $CUDA_ROOT"; echo "CCCL headers: ${CCCL:-not found}"
  echo; "$PY" --version; "$PY" -c "import numpy, pytest, nanobind; print('numpy', numpy.__version__, 'pytest', pytest.__version__, 'nanobind', nanobind.__version__)"
  echo; nproc; free -g | head -2
} > "$RESULTS/environment.txt" 2>&1
note "GPU: $(nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader 2>/dev/null || echo unknown)"
[ -n "$CCCL" ] || { note "no CCCL headers under $CUDA_ROOT: cannot build"; exit 1; }

# Python packages this machine lacks (staged by device_prepare.sh), and the scenes.
SITE=/tmp/ploc-device-site
if ls build/device/wheels/*.whl >/dev/null 2>&1; then
  "$PY" -m pip install -q --no-index --no-deps --no-compile --target "$SITE" build/device/wheels/*.whl \
    >> "$RESULTS/environment.txt" 2>&1 || note "wheel install failed (see environment.txt)"
fi
export PYTHONPATH="$PWD:$SITE${PYTHONPATH:+:$PYTHONPATH}"
export PLOC_SHARED_SCENES="$PWD/build/device/scenes"
export PLOC_CUDA_MODULES="$PWD/build/ploc-cuda-device/modules"
export PYTHONUNBUFFERED=1 PYTHONDONTWRITEBYTECODE=1
[ -d "$PLOC_SHARED_SCENES" ] || note "WARNING: no $PLOC_SHARED_SCENES (run gpu/cuda/device_prepare.sh and carry build/device): shared-scene tests will skip"

# 2. Build both backends for this python and this toolkit.
export PY NVCC CUDA_ROOT CCCL
GENERATOR=$(command -v ninja >/dev/null && echo "-G Ninja" || true)
export GENERATOR
build='cmake -S gpu/cuda -B build/ploc-cuda-device $GENERATOR -DCMAKE_BUILD_TYPE=Release -DPLOC_CUDA=ON \
    -DPython_EXECUTABLE="$(realpath -s "$(command -v "$PY")")" -DPLOC_CCCL_INCLUDE="$CCCL" -DCMAKE_CUDA_COMPILER="$NVCC" \
    "-DCMAKE_CUDA_FLAGS=-L$CUDA_ROOT/lib64 -L$CUDA_ROOT/lib -L$CUDA_ROOT/targets/x86_64-linux/lib -I$CUDA_ROOT/include" \
  && cmake --build build/ploc-cuda-device --parallel "$(nproc)"'
run_step "build (CUDA sm_80/sm_90/PTX + native)" 240 build.log bash -c "$build" \
  || { note "build failed: nothing else can run"; exit 1; }
"$PY" -c "from ploc.gpu.cuda import native; print('probe:', native.cuda_unavailable() or 'usable'); print(native.cuda_module().device_description())" \
  2>&1 | tee -a "$RESULTS/summary.txt"

# 3. The GPU tests (gpu-marked ones included), and the native tests on this machine's CPU.
run_step "tests/test_cuda.py + tests/test_native.py" $(( $(left) < 150 ? $(left) : 150 )) tests.log \
  "$PY" -m pytest tests/test_cuda.py tests/test_native.py -p ploc.gpu.cuda.device_plugin -q -rs -n "$(( $(nproc) < 8 ? $(nproc) : 8 ))" -p no:cacheprovider

# 4. The benchmark: 1M and 10M triangles, binary and collapsed.
run_step "GPU benchmark" $(( $(left) < 150 ? $(left) : 150 )) bench.log \
  "$PY" gpu/cuda/bench/gpu_bench.py --json "$RESULTS/bench.json" --repeats 10 --check-native

# 5. The shared tests with the cuda execution, on what time is left.
run_step "shared tests with the cuda execution" $(( $(left) - 5 )) shared_tests.log \
  "$PY" -m pytest tests/test_equivalence.py tests/test_oracle.py tests/test_termination.py tests/test_properties.py \
    -k "cuda or properties" -p ploc.gpu.cuda.device_plugin -q -rs -n "$(nproc)" --dist loadgroup -p no:cacheprovider
note "done in $(elapsed) s"
