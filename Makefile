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

# Until the trained controllers land, the demo builds the default room's scene, plays the
# authored sit clip in it kinematically and renders the video.
demo: setup
	$(BIN)/scenesit build-scene scenes/default/scan.ply --out runs/demo/scene
	$(BIN)/scenesit play-clip sit --scene runs/demo/scene --out runs/demo/sit
	$(BIN)/scenesit render runs/demo/sit --out runs/demo/sit.mp4
	@echo "demo: video at runs/demo/sit.mp4, scene at runs/demo/scene/scene.xml"

test: setup
	$(BIN)/python -m pytest -q -m "not slow"

test-all: setup
	$(BIN)/python -m pytest -q

bench: setup
	$(BIN)/python -m benchmarks.run

clean:
	rm -rf runs .pytest_cache
