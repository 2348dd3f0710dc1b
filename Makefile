# The README's two commands. Each creates .venv if missing and installs into it.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
export MUJOCO_GL ?= egl

.PHONY: demo test test-all test-slow docs compile install install-dev install-docs bench models \
	wheel-check clean

$(BIN)/python:
	$(PY) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip

install: $(BIN)/python
	$(BIN)/pip install -q -e .

install-dev: $(BIN)/python
	$(BIN)/pip install -q -e ".[dev]"

install-docs: $(BIN)/python
	$(BIN)/pip install -q -e ".[docs,dev]"

# numba compiles the run loop once per installation and source version (1-3 min on
# 2 cores); said on stderr with its measured time, then loaded from the disk cache.
compile: install
	$(BIN)/multilift compile

# Main job: the four-helicopter transport end to end, with plots and a video
# (renders/transport_4heli/; a second demo writes renders/transport_4heli-2/).
demo: install
	$(BIN)/multilift compile
	$(BIN)/multilift run transport_4heli --video

# The default suite (long cases marked `slow` are deselected): <= 5 min on 2 cores.
test: install-dev
	$(BIN)/multilift compile
	$(BIN)/python -m pytest -q

# Only the long cases (full flights, studies, Dask clusters, ...); CI runs them after `make test`.
test-slow: install-dev
	$(BIN)/multilift compile
	$(BIN)/python -m pytest -q -m slow

# Everything: the default suite and the long cases.
test-all: install-dev
	$(BIN)/multilift compile
	$(BIN)/python -m pytest -q -m "slow or not slow"

# The documentation site into site/ (strict: a broken link or reference fails).
docs: install-docs
	$(BIN)/python -m mkdocs build --strict

bench: install
	$(BIN)/multilift bench

# Regenerate the committed MJCF of the four scenarios (a test fails if they are stale).
models: install
	for s in hover_mc_cable_angle hover_mc_stiffness transport_4heli transport_6heli; do $(BIN)/multilift model $$s -o models/$$s.xml; done

# The package as a user gets it: sdist + wheel, the wheel alone in a fresh venv, commands
# run from an empty folder (what .ci/run does after `make test`; needs PyPI).
wheel-check:
	bash .ci/wheel_check.sh

clean:
	rm -rf renders site .pytest_cache
