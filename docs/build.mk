# The docs site (make fragment, included by the Makefile).
#   make docs-build   the docs build step (figures, animations, lesson outputs from real runs, into
#                     docs/generated/), then mkdocs build --strict into site/
#   make docs         docs-build, then serve the site on http://127.0.0.1:$(DOCS_PORT) (Ctrl-C stops it)
# The docs tests (tests/test_docs.py) run the same two steps into a temporary folder, then check the
# site in Debian's headless chromium (in .ci/apt-packages.txt); they need nothing built beforehand.
DOCS_PORT ?= 8000

.PHONY: docs docs-build docs-figures

docs-figures: $(STAMP)
	$(BIN)/python docs/tools/generate.py

docs-build: docs-figures
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict --site-dir site

docs: docs-build
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs serve --strict --dev-addr 127.0.0.1:$(DOCS_PORT)
