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

# The main job on the bundled default room (one person per seat, the rule-timed hierarchy over the
# trained subtask policies), then one person seated from a sit-ready start on its armchair.
demo: setup
	$(BIN)/scenesit populate-room --out runs/demo/room --force
	$(BIN)/scenesit sit --scene runs/demo/room/scene --seat chair --out runs/demo/sit --video --force
	@echo "demo: runs/demo/room/report.html (video.mp4, plot.png, report.json, bvh/); runs/demo/sit/video.mp4"

test: setup
	$(BIN)/python -m pytest -q -m "not slow"

test-all: setup
	$(BIN)/python -m pytest -q

bench: setup
	$(BIN)/python -m benchmarks.run

clean:
	rm -rf runs .pytest_cache
