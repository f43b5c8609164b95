# SDF Raymarch — make help lists the targets. Every target that needs the environment sets it
# up first, so `make demo` and `make test` work on a fresh machine by themselves.
PY := .venv/bin/python
SETUP_STAMP := .venv/.requirements.sha

# Blender lines the suite runs on, each as the bpy module in its own environment
# (tools/versions.sh; 5.0 is the pinned .venv). make test runs the oldest and the newest too.
VERSIONS := 4.2 4.5 5.0 5.3
TEST_VERSIONS := 4.2 5.3

.DEFAULT_GOAL := help
.PHONY: help setup build lint test test-gui test-unit test-versions docs clean

help:  ## list the targets
	@grep -E '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | sed -E 's/:.*## /\t/' | awk -F'\t' '{printf "  make %-12s %s\n", $$1, $$2}'

setup: $(SETUP_STAMP)  ## .venv with pinned packages, and the Debian tools the tests need
	@bash tools/setup.sh

$(SETUP_STAMP): requirements.txt
	@bash tools/setup.sh

build: setup  ## the extension zip build/sdf_raymarch-VERSION.zip, wheels bundled and validated
	$(PY) tools/build_extension.py

lint: setup  ## ruff (pyproject.toml says which checks) over the whole checkout
	$(PY) -m ruff check .

# The GUI tests run once, in their own step: they need root and the chroot, and a machine that
# cannot run them says so and goes on (unless CI is set, see tests/gui_harness.py).
# The version environments come first: the pinned suite's cross-version tests (marker
# `versions`) open files of one Blender in another.
test: setup lint  ## run every test: lint, the suite on the pinned and newest bpy, the bpy tests on the oldest, then test-gui
	@bash tools/versions.sh ensure $(TEST_VERSIONS)
	$(PY) -m pytest -q -m "not gui"
	@bash tools/versions.sh suites $(TEST_VERSIONS)
	@$(MAKE) --no-print-directory test-gui

test-versions: setup  ## the non-GUI suite on bpy 5.0 and 5.3, its bpy tests on 4.2 LTS and 4.5 LTS (cached envs)
	@bash tools/versions.sh test $(VERSIONS)

# chroot.sh runs first, outside pytest, so its one-time builds (about 1.5 and 3 minutes) show
# progress; exit 77 (cannot run here) is left for the tests to skip or, under CI, fail, and 78
# (Debian unstable's Blender not installable at present) for the sid test to skip.
test-gui: build  ## real-window tests, Blender 4.3.2 (trixie) and blender -b on 5.2 (sid); root
	@bash tools/gui/chroot.sh ensure || [ $$? = 77 ]
	@SDF_GUI_SUITE=sid bash tools/gui/chroot.sh ensure || { rc=$$?; [ $$rc = 77 ] || [ $$rc = 78 ]; }
	$(PY) -m pytest -q -m gui -rs

test-unit: setup  ## the pure-Python tests only (no GPU, no Blender)
	$(PY) -m pytest -q -m "not gpu and not blender and not gui"

docs: setup  ## regenerate docs/nodes.md and docs/settings.md from their declarations
	$(PY) -m sdf_nodes catalog > docs/nodes.md
	$(PY) -m sdf_nodes settings > docs/settings.md

clean:  ## remove build outputs (keeps .venv and the cached GUI chroot)
	rm -rf build out wheels .pytest_cache

.PHONY: bench
bench: setup  ## performance figures as side-by-side ratios; writes out/bench.json
	$(PY) -m bench -o out/bench.json

.PHONY: gallery
gallery: setup  ## render every demo and the maxSteps strip into out/gallery/
	$(PY) tools/gallery.py --out out/gallery

.PHONY: demo
demo: setup  ## render the demo city through Blender's batch path and export its GLSL (out/demo/)
	$(PY) tools/demo.py --out out/demo
