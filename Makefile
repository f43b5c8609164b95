# SDF Raymarch — make help lists the targets. Every target that needs the environment sets it
# up first, so `make demo` and `make test` work on a fresh machine by themselves.
PY := .venv/bin/python
SETUP_STAMP := .venv/.requirements.sha

.DEFAULT_GOAL := help
.PHONY: help setup build test test-unit docs clean

help:  ## list the targets
	@grep -E '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | sed -E 's/:.*## /\t/' | awk -F'\t' '{printf "  make %-12s %s\n", $$1, $$2}'

setup: $(SETUP_STAMP)  ## .venv with pinned packages, and the Debian tools the tests need
	@bash tools/setup.sh

$(SETUP_STAMP): requirements.txt
	@bash tools/setup.sh

build: setup  ## the extension zip build/sdf_raymarch-VERSION.zip, wheels bundled and validated
	$(PY) tools/build_extension.py

test: setup  ## run every test
	$(PY) -m pytest -q

test-unit: setup  ## the pure-Python tests only (no GPU, no Blender)
	$(PY) -m pytest -q -m "not gpu and not blender"

docs: setup  ## regenerate docs/nodes.md from the node catalogue
	$(PY) -m sdf_nodes catalog > docs/nodes.md

clean:  ## remove build outputs (keeps .venv)
	rm -rf build out wheels .pytest_cache
