# gpu/cuda: the CCCL PLOC build (included by the top-level Makefile; paths are from the repo root).
#
# One CMake build folder, build/ploc-cuda (gitignored), holds both backends:
#   _ploc_native  the pipeline on Thrust's OpenMP system (g++), what the shared tests run here
#   _ploc_cuda    the same pipeline compiled by nvcc (sm_80, sm_90, PTX by default): CI has no GPU, so
#                 this is the compile (and link) check; on a GPU machine the module runs.
# The toolkit comes from PyPI (the `cuda` extra: nvidia-cuda-nvcc, -runtime, -crt, -cccl,
# nvidia-nvvm), so the targets depend on the venv ($(STAMP)). The stamp depends on every source,
# so `make test` rebuilds only when one changes (and ninja then rebuilds only what it touches).
# PLOC_CUDA_BUILD_GPU=0 skips the nvcc part (e.g. a machine without the cuda extra);
# PLOC_CUDA_ARCHS=90 compiles for sm_90 alone (CMakeLists.txt; the default is 80;90;90-virtual).

PLOC_CUDA_BUILD := build/ploc-cuda
PLOC_CUDA_BUILD_GPU ?= 1
PLOC_CUDA_SOURCES := $(shell find gpu/cuda/include gpu/cuda/src gpu/cuda/examples -type f 2>/dev/null) \
	gpu/cuda/CMakeLists.txt gpu/cuda/build.mk
PLOC_CUDA_GENERATOR := $(if $(shell command -v ninja 2>/dev/null),-G Ninja,)

TEST_PREREQS += $(PLOC_CUDA_BUILD)/.built

$(PLOC_CUDA_BUILD)/.built: $(STAMP) $(PLOC_CUDA_SOURCES)
	@site=$$($(BIN)/python -c "import sysconfig; print(sysconfig.get_paths()['purelib'])"); \
	cu=$$site/nvidia/cu13; \
	cuda_flags=; \
	if [ "$(PLOC_CUDA_BUILD_GPU)" = 1 ]; then \
		test -x $$cu/bin/nvcc || { echo "gpu/cuda: nvcc not found in $$cu/bin (pip install -e '.[cuda]')"; exit 1; }; \
		cuda_flags="-DPLOC_CUDA=ON -DCMAKE_CUDA_COMPILER=$$cu/bin/nvcc $(if $(PLOC_CUDA_ARCHS),-DPLOC_CUDA_ARCHS=$(PLOC_CUDA_ARCHS))"; \
	fi; \
	echo "gpu/cuda: configuring $(PLOC_CUDA_BUILD) (CUDA backend: $(PLOC_CUDA_BUILD_GPU))"; \
	mkdir -p $(PLOC_CUDA_BUILD); \
	cmake -S gpu/cuda -B $(PLOC_CUDA_BUILD) $(PLOC_CUDA_GENERATOR) -DCMAKE_BUILD_TYPE=Release \
		-DPython_EXECUTABLE=$(abspath $(BIN)/python) -DPLOC_CCCL_INCLUDE=$$cu/include/cccl \
		$$cuda_flags "-DCMAKE_CUDA_FLAGS=-L$$cu/lib -I$$cu/include" > $(PLOC_CUDA_BUILD).configure.log 2>&1 \
		|| { cat $(PLOC_CUDA_BUILD).configure.log; exit 1; }
	@start=$$(date +%s); cmake --build $(PLOC_CUDA_BUILD) --parallel $(JOBS) \
		&& echo "gpu/cuda: built both backends in $$(( $$(date +%s) - start )) s"
	@touch $@
