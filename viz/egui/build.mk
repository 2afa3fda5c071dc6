# The egui step-through debugger (viz/egui), a make fragment included by the Makefile.
#   make egui            build viz/egui/target/release/ploc-debugger, the optimised debugger
#   make egui-background start the lean build (egui-test profile) in the background; part of `make demo`
#   make egui-fixtures   write the Rust tests' traces with the Python reference into build/egui-fixtures/
#   make egui-test       cargo build --all-targets, the fixtures, cargo test; part of `make test`
# Needs cargo >= 1.95 (rustup.rs). `make test` builds the binary and every test in the light
# `egui-test` profile (Cargo.toml), together (egui-all), so the egui stack is compiled once, and
# the Python tests run that binary ($PLOC_DEBUGGER); `make egui` builds the optimised release
# binary. `ploc debug` runs the freshest of the two, and builds the lean one itself when neither is
# there (reference/cli/debug.py). The image snapshots are rasterised on the CPU by the tests.
EGUI_DIR := viz/egui
EGUI_FIXTURES := build/egui-fixtures
CARGO ?= cargo
EGUI_PROFILE := egui-test
# The Python tests (tests/test_egui_debugger.py, `ploc debug`) run the binary `make test` built.
export PLOC_DEBUGGER ?= $(CURDIR)/$(EGUI_DIR)/target/$(EGUI_PROFILE)/ploc-debugger

TEST_PREREQS += egui-test
DEMO_PREREQS += egui-background

.PHONY: egui egui-all egui-background egui-fixtures egui-test egui-cargo

egui-cargo:
	@command -v $(CARGO) > /dev/null || { echo "viz/egui needs cargo (Rust >= 1.95; https://rustup.rs)" >&2; exit 1; }

egui: egui-cargo
	cd $(EGUI_DIR) && $(CARGO) build --release --locked

# After `make demo` the debugger opens at once: its lean binary is compiled while the learner reads
# the demo's report (niced; cargo's lock makes `ploc debug` wait for it, with a progress bar, if it
# is still running). Without cargo, `ploc debug` says what to install.
egui-background:
	@if command -v $(CARGO) > /dev/null; then \
		mkdir -p build; \
		echo "building the debugger in the background for ploc debug (log: build/egui-debugger.log)"; \
		cd $(EGUI_DIR) && nohup nice -n 10 $(CARGO) build --profile $(EGUI_PROFILE) --locked --bin ploc-debugger \
			> $(CURDIR)/build/egui-debugger.log 2>&1 < /dev/null & \
	fi

# --all-targets builds the binary, the tests and the example with one feature set (dev-dependencies
# change some crates' features), so the egui stack is compiled once and `cargo test` only runs.
egui-all: egui-cargo
	cd $(EGUI_DIR) && $(CARGO) build --profile $(EGUI_PROFILE) --locked --all-targets

# Rewritten when the reference changes: the traces are its output, so the Rust tests always read
# what the current reference writes.
$(EGUI_FIXTURES)/.stamp: $(STAMP) $(shell find reference -name '*.py') $(EGUI_DIR)/build.mk
	@mkdir -p $(EGUI_FIXTURES)
	$(BIN)/ploc trace builtin:teaching --impl vectorized --leaves adaptive -o $(EGUI_FIXTURES)/teaching.trace --json > /dev/null
	$(BIN)/ploc trace builtin:teaching --impl sequential --leaves adaptive -o $(EGUI_FIXTURES)/teaching-seq.trace --json > /dev/null
	$(BIN)/ploc trace builtin:teaching --impl vectorized --leaves adaptive --radius 2 -o $(EGUI_FIXTURES)/teaching-r2.trace --json > /dev/null
	$(BIN)/ploc trace builtin:random --impl vectorized -o $(EGUI_FIXTURES)/random.trace --json > /dev/null
	$(BIN)/ploc trace builtin:copies --impl vectorized --leaves 4 -o $(EGUI_FIXTURES)/copies.trace --json > /dev/null
	$(BIN)/ploc trace builtin:copies:n=64 --impl vectorized --ties paper -o $(EGUI_FIXTURES)/copies-paper.trace --json > /dev/null
	touch $@

egui-fixtures: $(EGUI_FIXTURES)/.stamp

# The Rust tests need no display and no GPU (the snapshots are rasterised on the CPU).
egui-test: egui-all egui-fixtures
	cd $(EGUI_DIR) && $(CARGO) test --profile $(EGUI_PROFILE) --locked
