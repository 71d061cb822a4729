# scenesit: `make demo` runs the main job on the bundled default room, `make test` the tests.
# Both set up first (idempotent): Debian GL/EGL libraries where root and missing, .venv, package.
VENV  := .venv
BIN   := $(VENV)/bin
STAMP := $(VENV)/.setup-stamp
export MUJOCO_GL ?= egl
export PYOPENGL_PLATFORM ?= egl

.PHONY: setup demo test test-all bench clean

setup: $(STAMP)

$(STAMP): pyproject.toml scripts/setup.sh
	bash scripts/setup.sh
	touch $(STAMP)

demo: setup
	$(BIN)/scenesit demo --out runs/demo

test: setup
	$(BIN)/python -m pytest -q -m "not slow"

test-all: setup
	$(BIN)/python -m pytest -q

bench: setup
	$(BIN)/python -m benchmarks.run

clean:
	rm -rf runs .pytest_cache
