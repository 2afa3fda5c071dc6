"""The production PLOC on CCCL: one C++ source, two backends (see gpu/cuda/README.md).

- `native`: the pipeline compiled by the host compiler with Thrust's OpenMP backend (any CPU).
- `cuda`: the same pipeline compiled by nvcc, with the GPU fast paths (shared-memory window search,
  packed 64-bit keys with atomicMin, CUB radix sort, the cluster count kept on the device).

Both return the reference's tree and trace bit for bit; `ploc.gpu.cuda.native` is their Python face and
what `reference/tools/executions.py` registers.
"""
