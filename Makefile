# The README's two commands. Each creates .venv if missing and installs into it.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
export MUJOCO_GL ?= egl

.PHONY: demo test install install-dev bench models wheel-check clean

$(BIN)/python:
	$(PY) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip

install: $(BIN)/python
	$(BIN)/pip install -q -e .

install-dev: $(BIN)/python
	$(BIN)/pip install -q -e ".[dev]"

# Main job: the four-helicopter transport end to end, with plots and a video.
demo: install
	$(BIN)/multilift run transport_4heli --video

test: install-dev
	$(BIN)/python -m pytest -q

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
	rm -rf renders .pytest_cache
