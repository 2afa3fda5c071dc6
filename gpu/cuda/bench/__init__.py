"""The CUDA backend's own benchmark (gpu_bench.py: 1M and 10M primitives on the device, run by
device_check.sh) and obvhs_ploc/, the independent Rust PLOC that reference/cli/programs/cpu_bench.py
and native_profile.py time beside the native build."""
