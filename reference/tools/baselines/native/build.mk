# reference/tools/baselines/native: the C++ baselines (included by the top-level Makefile; paths
# are from the repo root). One small CMake build in build/baselines-native (gitignored), rebuilt
# when a source changes; needs only g++, OpenMP and the venv's nanobind.

BASELINES_NATIVE_BUILD := build/baselines-native
BASELINES_NATIVE_SOURCES := $(wildcard reference/tools/baselines/native/src/*) \
	reference/tools/baselines/native/CMakeLists.txt reference/tools/baselines/native/build.mk
BASELINES_NATIVE_GENERATOR := $(if $(shell command -v ninja 2>/dev/null),-G Ninja,)

TEST_PREREQS += $(BASELINES_NATIVE_BUILD)/.built

$(BASELINES_NATIVE_BUILD)/.built: $(STAMP) $(BASELINES_NATIVE_SOURCES)
	@mkdir -p $(BASELINES_NATIVE_BUILD)
	@cmake -S reference/tools/baselines/native -B $(BASELINES_NATIVE_BUILD) $(BASELINES_NATIVE_GENERATOR) \
		-DCMAKE_BUILD_TYPE=Release -DPython_EXECUTABLE=$(abspath $(BIN)/python) \
		> $(BASELINES_NATIVE_BUILD).configure.log 2>&1 || { cat $(BASELINES_NATIVE_BUILD).configure.log; exit 1; }
	@start=$$(date +%s); cmake --build $(BASELINES_NATIVE_BUILD) --parallel $(JOBS) \
		&& echo "baselines/native: built in $$(( $$(date +%s) - start )) s"
	@touch $@
