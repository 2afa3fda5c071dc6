# PLOC Lab: two commands do all the set-up on a fresh Debian or Ubuntu machine.
#   make demo   build the embedded default scene, print a report, write the BVH, trace and a picture
#   make test   the whole test suite (PLOC_STRICT=1 turns skips for missing dependencies into failures)
#   make schemas    write the C++, GLSL and Rust copies of the spec's schemas (reference/spec/schema),
#                   and redraw the layer picture of docs/architecture.md from the import graph
#   make contracts  the import layers (who may import whom), checked by import-linter
#   make mutation   the planted bugs, and which independent test kills each (docs/how-we-know.md)

PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.ploc-installed
APT_PACKAGES := $(shell grep -v '^\#' .ci/apt-packages.txt)
JOBS ?= 2

.PHONY: demo test setup system-packages clean contracts mutation schemas
.DEFAULT_GOAL := demo

# Each component adds its build steps to these lists in its own fragment (gpu/cuda/build.mk, ...):
#   TEST_PREREQS  targets `make test` builds before running the suite
#   DEMO_PREREQS  targets `make demo` builds first
TEST_PREREQS :=
DEMO_PREREQS :=
-include gpu/cuda/build.mk viz/build.mk viz/egui/build.mk docs/build.mk \
	reference/tools/baselines/native/build.mk

demo: $(STAMP) $(DEMO_PREREQS)
	$(BIN)/ploc demo

test: $(STAMP) $(TEST_PREREQS)
	$(BIN)/python -m pytest -n $(JOBS) --dist loadgroup

setup: $(STAMP)

# The import layers of docs/design.md (pyproject.toml, [tool.importlinter]): the contracts, kept or broken.
contracts: $(STAMP)
	$(BIN)/lint-imports --config pyproject.toml

# The copies of the spec's schemas in C++, GLSL and Rust (reference/tools/schemas); committed, and
# tests/test_schemas.py fails when one differs from what this writes.
schemas: $(STAMP)
	$(BIN)/python -m ploc.reference.tools.schemas
	$(BIN)/python docs/tools/layers.py

# The planted bugs of docs/how-we-know.md, each run against the independent checks alone (minutes).
mutation: $(STAMP) $(TEST_PREREQS)
	$(BIN)/python -m tests.mutation.run

# Debian packages: installed when we are root, otherwise named so the user can install them.
system-packages:
	@missing=$$(for p in $(APT_PACKAGES); do dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null | grep -q "ok installed" || echo $$p; done); \
	if [ -z "$$missing" ]; then exit 0; fi; \
	if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
		echo "installing Debian packages:" $$missing; \
		( (apt-get update -qq || true) && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $$missing ) \
			> .apt-install.log 2>&1 || { cat .apt-install.log; exit 1; }; \
	else \
		echo "note: these Debian packages are missing and need root to install:" $$missing; \
		echo "      sudo apt-get install" $$missing; \
	fi

# Editable, without the package build's CMake step (SKBUILD_WHEEL_CMAKE=false): the native and CUDA
# modules come from gpu/cuda/build.mk's own build folder, so nothing is compiled twice.
$(STAMP): pyproject.toml .ci/apt-packages.txt
	@$(MAKE) --no-print-directory system-packages
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	@echo "installing Python packages into $(VENV) (log: .pip-install.log)"
	@{ $(BIN)/python -m pip install -q --upgrade pip && SKBUILD_WHEEL_CMAKE=false $(BIN)/python -m pip install -q -e ".[all]"; } \
		> .pip-install.log 2>&1 || { cat .pip-install.log; exit 1; }
	touch $@

clean:
	rm -rf out build site .pytest_cache .hypothesis
